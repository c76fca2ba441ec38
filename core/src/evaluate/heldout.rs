//! Held-out evaluation: training and held-out sequences split by episode, and how well a map
//! learned on the training part predicts the held-out part (next states, next sequences' scores,
//! actions).

use crate::dataset::Dataset;
use crate::learn::{LogLikelihood, Map, MapError};
use crate::model::{
    episodes_of, forward_log_likelihood, one_step_log_density, BeliefParams, LogScore, ModelError,
    ObservationModel, TransitionModel,
};
use crate::nav::experiment::classify_all;
use crate::nav::NavError;
use std::collections::BTreeMap;

/// Training and held-out sequences.
#[derive(Debug, Clone)]
pub struct Split {
    pub train: Dataset,
    pub test: Dataset,
}

/// Episodes `every − 1`, `2·every − 1`, ... (by episode id) are held out; the rest train.
pub fn split_by_episode(dataset: &Dataset, every: u32) -> Split {
    let every = every.max(2);
    Split {
        train: dataset.filter(|_, m| m.episode % every != every - 1),
        test: dataset.filter(|_, m| m.episode % every == every - 1),
    }
}

/// The first `1 − fraction` of the sequences (in recorded order, the cut rounded to the nearest
/// sequence) train and the rest are held out; a `fraction` outside (0, 1) holds out nothing (at
/// or below 0) or everything (at or above 1, or not a number).
pub fn split_tail(dataset: &Dataset, fraction: f64) -> Split {
    let cut = ((1.0 - fraction) * dataset.len() as f64).round() as usize;
    Split {
        train: dataset.filter(|i, _| i < cut),
        test: dataset.filter(|i, _| i >= cut),
    }
}

/// Held-out next-state log-likelihood: `dataset` classified with `map`, its transitions scored
/// by the map's graph with additive `smoothing` (unknown rows score `1/N`).
pub fn heldout_next_state(
    map: &Map,
    dataset: &Dataset,
    smoothing: f64,
) -> Result<LogLikelihood, NavError> {
    let states = classify_all(map, dataset)?;
    let (actions, episodes) = dataset.actions_and_episodes();
    map.graph
        .log_likelihood(&states, &actions, &episodes, smoothing)
        .map_err(|e| NavError::Map(e.into()))
}

/// Held-out likelihoods of the next sequence's scores: the HMM forward log-likelihood (nats per
/// sequence) and the one-step predictive density (nats per transition), with `model`'s
/// transitions and the map's Gaussians (`settings` of the filter).
pub fn heldout_densities(
    map: &Map,
    model: &TransitionModel,
    dataset: &Dataset,
    settings: &BeliefParams,
) -> Result<(LogScore, LogScore), ModelError> {
    let obs = ObservationModel::from_map(map, settings.sigma_floor)?;
    let episodes = episodes_of(map, dataset, |_| true)?;
    let forward = forward_log_likelihood(model, &obs, settings, &episodes)?;
    let one_step = one_step_log_density(model, &obs, settings.transition_pseudocount, &episodes)?;
    Ok((forward, one_step))
}

/// Held-out accuracy of predicting a sequence's action by the majority action of its state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ActionAccuracy {
    /// Fraction of held-out sequences whose action equals their state's majority training action.
    pub accuracy: f64,
    /// The same for always predicting the overall majority training action.
    pub baseline: f64,
    pub train: u32,
    pub test: u32,
}

/// Train on `train` (with its state assignments), test on `test` classified by `map`.
pub fn majority_action_accuracy(
    map: &Map,
    train: &Dataset,
    train_assignments: &[u32],
    test: &Dataset,
) -> Result<ActionAccuracy, MapError> {
    let mut per_state: BTreeMap<u32, BTreeMap<u32, u32>> = BTreeMap::new();
    let mut overall: BTreeMap<u32, u32> = BTreeMap::new();
    for (m, &s) in train.meta().iter().zip(train_assignments) {
        *per_state.entry(s).or_default().entry(m.action).or_default() += 1;
        *overall.entry(m.action).or_default() += 1;
    }
    // the most frequent action; ties go to the smaller id (BTreeMap order, strict >)
    let majority = |counts: &BTreeMap<u32, u32>| {
        let mut best: Option<(u32, u32)> = None;
        for (&a, &c) in counts {
            if best.is_none_or(|(_, bc)| c > bc) {
                best = Some((a, c));
            }
        }
        best.map(|b| b.0)
    };
    let fallback = majority(&overall);
    let (mut hit, mut base) = (0u32, 0u32);
    for i in 0..test.len() {
        let s = map.classify(test.sequence(i))?;
        let predicted = per_state.get(&s).and_then(majority).or(fallback);
        let truth = test.meta()[i].action;
        hit += u32::from(predicted == Some(truth));
        base += u32::from(fallback == Some(truth));
    }
    let n = test.len().max(1) as f64;
    Ok(ActionAccuracy {
        accuracy: f64::from(hit) / n,
        baseline: f64::from(base) / n,
        train: train.len() as u32,
        test: test.len() as u32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{turn_action_table, SequenceMeta};

    fn ten_sequences() -> Dataset {
        let mut d = Dataset::new(vec![0.0], 1, 20.0, 250.0, turn_action_table(), "t");
        for i in 0..10u32 {
            let meta = SequenceMeta {
                episode: i / 4,
                action: 0,
                avoid: false,
                start_pose: None,
                region: None,
            };
            d.push(&[f64::from(i)], meta).expect("valid");
        }
        d
    }

    #[test]
    fn split_tail_holds_out_the_last_fraction_in_order() {
        let d = ten_sequences();
        // 0.75 · 10 = 7.5 rounds to 8 training sequences.
        let s = split_tail(&d, 0.25);
        assert_eq!(
            s.train.readings(),
            &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
        );
        assert_eq!(s.test.readings(), &[8.0, 9.0]);
        assert_eq!(s.test.meta()[0].episode, 2);
        assert_eq!(split_tail(&d, 0.0).test.len(), 0);
        assert_eq!(split_tail(&d, f64::NAN).test.len(), 10);
        assert_eq!(split_tail(&d, 1.0).train.len(), 0);
    }

    #[test]
    fn split_by_episode_holds_out_every_nth_episode() {
        let d = ten_sequences(); // episodes 0 0 0 0 1 1 1 1 2 2
        let s = split_by_episode(&d, 2);
        assert_eq!(s.test.readings(), &[4.0, 5.0, 6.0, 7.0]);
        assert_eq!(s.train.len(), 6);
        // every < 2 is read as 2.
        assert_eq!(split_by_episode(&d, 0).test.len(), 4);
    }
}
