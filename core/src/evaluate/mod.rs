//! Evaluating learned maps, above learning, the probabilistic model and navigation (it uses all
//! three and none of them uses it):
//!
//! - [`heldout`]: training and held-out sequences split by episode, and how well a map learned on
//!   the training part predicts the held-out part (next states, the next sequence's scores,
//!   actions);
//! - [`auto`]: `--isodata auto`, ISODATA's parameters chosen by the held-out one-step predictive
//!   density of the transitions;
//! - [`purity`](mod@purity): the states against ground truth (region labels and headings of simulated data),
//!   never used by the robot.
//!
//! The experiments of `docs/experiments.md` (`sonarmap sweep`) are built from these and from
//! `nav::experiment`.

pub mod auto;
pub mod heldout;
pub mod purity;

pub use auto::{
    candidate_params, choose_isodata, learn_auto, AutoError, AutoIsodata, AutoReport,
    CandidateScore, Criterion,
};
pub use heldout::{
    heldout_densities, heldout_next_state, majority_action_accuracy, split_by_episode,
    ActionAccuracy, Split,
};
pub use purity::{heading_bin, purity, region_purities};
