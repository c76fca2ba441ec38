use super::*;

/// States: A = 0, B = 1, C = 2 (looks the same whichever way it is reached), G = 3 (goal),
/// D = 4 (dead end). From C, turn 0 leads to G when the robot came from A and to D when it came
/// from B; turn 1 the other way round. Four episodes, nothing avoided:
/// A -0-> C -0-> G, B -0-> C -0-> D, A -0-> C -1-> D, B -0-> C -1-> G.
fn aliased() -> (Vec<u32>, Vec<u32>, Vec<bool>, Vec<u32>) {
    let states = vec![0, 2, 3, 1, 2, 4, 0, 2, 4, 1, 2, 3];
    let actions = vec![0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 1, 0];
    let episodes = vec![0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3];
    (states, actions, vec![false; 12], episodes)
}

fn model(kappa: f64) -> HistoryModel {
    let (states, actions, avoided, episodes) = aliased();
    let data = HistoryData {
        states: &states,
        actions: &actions,
        avoided: &avoided,
        episodes: &episodes,
    };
    let params = HistoryParams {
        backoff: kappa,
        with_action: true,
    };
    HistoryModel::from_training(&data, 5, 2, &[0, 1], &[1.0; 10], params).expect("model")
}

fn plan_params() -> PlanParams {
    PlanParams {
        actions: vec![0, 1],
        unexplored_pseudocount: 1.0,
        give_up_cost: 100.0,
        ..PlanParams::default()
    }
}

#[test]
fn triples_are_numbered_after_the_roots_in_key_order() {
    let m = model(1.0);
    // (A,0,C) (B,0,C) (C,0,G) (C,0,D) (C,1,G) (C,1,D): ids 5..=10.
    assert_eq!(m.n_split(), 11);
    assert_eq!(m.triple(0, 0, 2), Some(5));
    assert_eq!(m.triple(1, 0, 2), Some(6));
    assert_eq!(m.triple(2, 0, 3), Some(7));
    assert_eq!(m.triple(2, 0, 4), Some(8));
    assert_eq!(m.triple(2, 1, 3), Some(9));
    assert_eq!(m.triple(2, 1, 4), Some(10));
    assert_eq!(m.triple(0, 1, 2), None);
    assert_eq!(&m.current()[5..], &[2, 2, 3, 4, 3, 4]);
    // Root C under turn 0: one transition to (C,0,G), one to (C,0,D).
    assert_eq!(m.planning_row(2, 0), (&[(7, 1.0), (8, 1.0)][..], 2.0));
    // Came from A: turn 0 went to G once, turn 1 to D once.
    assert_eq!(m.planning_row(5, 0), (&[(7, 1.0)][..], 1.0));
    assert_eq!(m.planning_row(5, 1), (&[(10, 1.0)][..], 1.0));
}

#[test]
fn the_split_plan_tells_the_look_alike_places_apart_by_hand() {
    let m = model(1.0);
    let goal = Goal::state(5, 3).expect("goal");
    let p = m.plan(&goal, &plan_params()).expect("plan");
    // V(G) = 0; D has no data: Q = 1 + β L / β = 101, so V(D) = L = 100.
    assert_eq!(p.values()[3], 0.0);
    assert_eq!(p.values()[4], 100.0);
    assert_eq!(p.values()[8], 100.0);
    // Root C: R = (V(C,0,G) + V(C,0,D) + β L) / (2 + β) = 200 / 3 for either turn.
    let root_c = 1.0 + 200.0 / 3.0;
    assert!((p.q(2, 0) - root_c).abs() < 1e-9 && (p.q(2, 1) - root_c).abs() < 1e-9);
    // From A: turn 0 = 1 + (1 · 0 + κ · 200/3) / (1 + κ) = 34.33…; turn 1 = 1 + (100 + 200/3) / 2.
    let good = 1.0 + (200.0 / 3.0) / 2.0;
    let bad = 1.0 + (100.0 + 200.0 / 3.0) / 2.0;
    assert!((p.q(5, 0) - good).abs() < 1e-9, "{}", p.q(5, 0));
    assert!((p.q(5, 1) - bad).abs() < 1e-9, "{}", p.q(5, 1));
    assert!((p.q(6, 0) - bad).abs() < 1e-9 && (p.q(6, 1) - good).abs() < 1e-9);
    assert_eq!(p.policy()[5], 0);
    assert_eq!(p.policy()[6], 1);
    // V(A) = 1 + (2 · V(A,0,C) + β L) / (2 + β) with V(A,0,C) = 34.33…
    assert!((p.values()[0] - (1.0 + (2.0 * good + 100.0) / 3.0)).abs() < 1e-9);
}

#[test]
fn a_huge_backoff_gives_back_the_first_order_plan() {
    let m = model(1e12);
    let goal = Goal::state(5, 3).expect("goal");
    let p = m.plan(&goal, &plan_params()).expect("plan");
    for z in 5..m.n_split() {
        let s = m.current()[z] as usize;
        for j in 0..2 {
            assert!((p.q(z, j) - p.q(s, j)).abs() < 1e-6, "z {z} j {j}");
        }
    }
}

#[test]
fn the_belief_remembers_where_it_came_from_by_hand() {
    let m = model(1.0);
    // First-order executed counts: A -0-> C twice, B -0-> C twice, C -0-> G, C -0-> D,
    // C -1-> D, C -1-> G.
    let mut counts = vec![0.0; 5 * 2 * 5];
    for (s, a, t, c) in [
        (0, 0, 2, 2.0),
        (1, 0, 2, 2.0),
        (2, 0, 3, 1.0),
        (2, 0, 4, 1.0),
    ] {
        counts[(s * 2 + a) * 5 + t] = c;
    }
    counts[(2 * 2 + 1) * 5 + 4] = 1.0;
    counts[(2 * 2 + 1) * 5 + 3] = 1.0;
    let executed = TransitionModel::from_dense(5, 2, counts, &[1.0; 5]).expect("executed");
    let params = BeliefParams {
        transition_pseudocount: 0.0,
        mix: 0.0,
        ..BeliefParams::default()
    };
    let mut b = Belief::new(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    m.predict(&mut b, &executed, 0, &params);
    // All of root A's mass goes to C, i.e. to the triple (A, 0, C).
    assert_eq!(b.probabilities()[5], 1.0);
    // Turn 0 from (A,0,C): its own count (1 to G) and κ = 1 of C's row (½ G, ½ D), over 1 + κ.
    m.predict(&mut b, &executed, 0, &params);
    let p = b.probabilities();
    assert!((p[7] - 0.75).abs() < 1e-12 && (p[8] - 0.25).abs() < 1e-12);
    let marginal = m.marginal(p);
    assert!((marginal[3] - 0.75).abs() < 1e-12 && (marginal[4] - 0.25).abs() < 1e-12);
    // The floor goes to the roots: mix 0.5 of a uniform π.
    let mut c = Belief::new(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mixed = BeliefParams { mix: 0.5, ..params };
    m.predict(&mut c, &executed, 0, &mixed);
    assert!((c.probabilities()[5] - 0.5).abs() < 1e-12);
    assert!((c.probabilities()[0] - 0.1).abs() < 1e-12);
    // Without the action in the history, (A, C) and (B, C) still differ.
    let (states, actions, avoided, episodes) = aliased();
    let data = HistoryData {
        states: &states,
        actions: &actions,
        avoided: &avoided,
        episodes: &episodes,
    };
    let no_action = HistoryParams {
        backoff: 1.0,
        with_action: false,
    };
    let m2 = HistoryModel::from_training(&data, 5, 2, &[0, 1], &[1.0; 10], no_action).expect("m");
    // (A,C) (B,C) (C,G) (C,D): the turn out of C no longer splits.
    assert_eq!(m2.n_split(), 9);
    assert_eq!(m2.triple(2, 1, 3), m2.triple(2, 0, 3));
}

#[test]
fn the_split_plan_refuses_bad_costs_like_the_plain_plan() {
    let m = model(1.0);
    let goal = Goal::state(5, 3).expect("goal");
    for costs in [vec![1.0], vec![0.0, f64::NAN], vec![-1.0, 0.0]] {
        let params = PlanParams {
            action_costs: costs.clone(),
            ..plan_params()
        };
        let err = m.plan(&goal, &params).expect_err("bad action costs");
        assert!(
            matches!(
                err,
                NavError::LengthMismatch { .. } | NavError::Invalid { .. }
            ),
            "{costs:?}: {err:?}"
        );
    }
    let params = PlanParams {
        give_up_cost: 0.5,
        ..plan_params()
    };
    assert!(m.plan(&goal, &params).is_err());
}
