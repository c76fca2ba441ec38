//! Pins down navigation on the learned map: value iteration on hand-made graphs (known expected
//! steps, unexplored pairs not taken as shortcuts, the most probable path), the belief update on
//! a two-state example computed by hand, the requested-turn model, the explorer's
//! `step_sequence_with` (chosen turns, same avoidance, random path unchanged) and a navigation run
//! on a tiny world that reaches the goal and beats random turns for a fixed seed.

use sonarmap_core::dataset::Dataset;
use sonarmap_core::explore::{ExploreParams, Explorer, RobotConfig};
use sonarmap_core::learn::{learn, LearnSettings};
use sonarmap_core::model::{BeliefParams, TransitionModel};
use sonarmap_core::nav::experiment::{classify_all, compare_navigation, map_controller, NavTask};
use sonarmap_core::nav::{
    plan, Belief, Goal, NavSettings, Navigator, PlanParams, RegionGoal, TrialParams,
};
use sonarmap_core::robot::Pose;
use sonarmap_core::world::World;

/// Dense counts `[(s·A + a)·N + s']` from `(s, a, s', count)` entries.
fn model(n: usize, a: usize, entries: &[(usize, usize, usize, f64)]) -> TransitionModel {
    let mut counts = vec![0.0; n * a * n];
    for &(s, act, t, c) in entries {
        counts[(s * a + act) * n + t] += c;
    }
    TransitionModel::from_dense(n, a, counts, &vec![1.0; n]).expect("model")
}

fn exact_params(actions: Vec<u32>) -> PlanParams {
    PlanParams {
        actions,
        unexplored_pseudocount: 0.0,
        ..PlanParams::default()
    }
}

#[test]
fn value_iteration_gives_the_expected_steps_of_a_chain() {
    // 0 -a0-> 1 -a0-> 2 (goal); a1 stays where it is.
    let m = model(
        3,
        2,
        &[
            (0, 0, 1, 5.0),
            (1, 0, 2, 5.0),
            (2, 0, 2, 5.0),
            (0, 1, 0, 5.0),
            (1, 1, 1, 5.0),
            (2, 1, 2, 5.0),
        ],
    );
    let goal = Goal::state(3, 2).expect("goal");
    let p = plan(&m, &goal, &exact_params(vec![0, 1])).expect("plan");
    assert_eq!(p.values(), &[2.0, 1.0, 0.0]);
    assert_eq!(&p.policy()[..2], &[0, 0]);
    assert!(p.iterations().1, "converged");
    let path = p.most_probable_path(&m, 0, 1.0).expect("path");
    assert_eq!(path.states, vec![0, 1, 2]);
    assert_eq!(path.actions, vec![0, 0]);
    assert_eq!(path.probability, 1.0);
}

#[test]
fn a_sure_two_step_route_beats_a_risky_direct_one() {
    // From 0: a0 reaches the goal (2) with probability 1/4 and stays otherwise (expected 4
    // steps); a1 goes to 1 for sure, and from 1 a0 reaches the goal for sure (2 steps).
    let m = model(
        3,
        2,
        &[
            (0, 0, 2, 1.0),
            (0, 0, 0, 3.0),
            (0, 1, 1, 4.0),
            (1, 0, 2, 4.0),
            (1, 1, 1, 4.0),
        ],
    );
    let goal = Goal::state(3, 2).expect("goal");
    let p = plan(&m, &goal, &exact_params(vec![0, 1])).expect("plan");
    assert!((p.values()[0] - 2.0).abs() < 1e-9, "{:?}", p.values());
    // Q(0, a0) = 1 + (3/4)·V(0) = 2.5: one risky try, then the sure route.
    assert!((p.q(0, 0) - 2.5).abs() < 1e-6, "Q(0, a0) = {}", p.q(0, 0));
    assert_eq!(p.policy()[0], 1);
    // A cost of 3 on a1 makes the direct route (4 expected steps) cheaper than 2 + 3.
    let costly = PlanParams {
        action_costs: vec![0.0, 3.0],
        ..exact_params(vec![0, 1])
    };
    let p = plan(&m, &goal, &costly).expect("plan");
    assert_eq!(p.policy()[0], 0);
    // The most probable path under the first policy is 0 -> 1 -> 2.
    let p = plan(&m, &goal, &exact_params(vec![0, 1])).expect("plan");
    let path = p.most_probable_path(&m, 0, 1.0).expect("path");
    assert_eq!(path.states, vec![0, 1, 2]);
}

#[test]
fn unexplored_pairs_are_not_taken_as_shortcuts() {
    // From 0, a0 reaches the goal in 3 sure steps (0 -> 1 -> 3 -> 2); a1 was tried once and led
    // straight to the goal. With β = 1 that single observation leaves half the row unexplored
    // (costing L = 100), so the sure route wins; a never-tried pair costs 1 + L.
    let m = model(
        4,
        2,
        &[
            (0, 0, 1, 10.0),
            (1, 0, 3, 10.0),
            (3, 0, 2, 10.0),
            (0, 1, 2, 1.0),
        ],
    );
    let goal = Goal::state(4, 2).expect("goal");
    let cautious = PlanParams {
        actions: vec![0, 1],
        unexplored_pseudocount: 1.0,
        give_up_cost: 100.0,
        ..PlanParams::default()
    };
    let p = plan(&m, &goal, &cautious).expect("plan");
    assert_eq!(p.policy()[0], 0);
    // Q(0, a1) = 1 + (1/2)·0 + (1/2)·100 = 51.
    assert!((p.q(0, 1) - 51.0).abs() < 1e-9, "{}", p.q(0, 1));
    // State 1's a1 was never tried: 1 + L.
    assert!((p.q(1, 1) - 101.0).abs() < 1e-9, "{}", p.q(1, 1));
    // Trusting the single observation (β = 0) takes the one-step shortcut.
    let p = plan(&m, &goal, &exact_params(vec![0, 1])).expect("plan");
    assert_eq!(p.policy()[0], 1);
    // State 3 is one sure step from the goal, less sure for β = 1: V = 1 + (1/11)·L.
    let v3 = plan(&m, &goal, &cautious).expect("plan").values()[3];
    assert!((v3 - (1.0 + 100.0 / 11.0)).abs() < 1e-9, "{v3}");
}

#[test]
fn qmdp_weighs_the_action_values_by_the_belief() {
    // Two non-goal states whose best actions differ; the belief decides.
    let m = model(
        3,
        2,
        &[
            (0, 0, 2, 4.0),
            (0, 1, 0, 4.0),
            (1, 1, 2, 4.0),
            (1, 0, 1, 4.0),
        ],
    );
    let goal = Goal::state(3, 2).expect("goal");
    let p = plan(&m, &goal, &exact_params(vec![0, 1])).expect("plan");
    assert_eq!(p.qmdp_action(&[0.9, 0.1, 0.0]), 0);
    assert_eq!(p.qmdp_action(&[0.1, 0.9, 0.0]), 1);
}

#[test]
fn belief_update_on_two_states_by_hand() {
    // P(·|0, a) = [1/4, 3/4], P(·|1, a) = [1/2, 1/2]; b = [0.8, 0.2].
    let m = model(
        2,
        1,
        &[
            (0, 0, 0, 1.0),
            (0, 0, 1, 3.0),
            (1, 0, 0, 2.0),
            (1, 0, 1, 2.0),
        ],
    );
    let params = BeliefParams {
        transition_pseudocount: 0.0,
        mix: 0.0,
        ..BeliefParams::default()
    };
    let mut b = Belief::new(&[0.8, 0.2]);
    b.predict(&m, 0, &params);
    // prediction: [0.8/4 + 0.2/2, 0.8·3/4 + 0.2/2] = [0.3, 0.7]
    assert!((b.probabilities()[0] - 0.3).abs() < 1e-15);
    // correction with likelihoods 0.6, 0.1: [0.18, 0.07] / 0.25
    b.correct(&[0.6f64.ln(), 0.1f64.ln()], 1.0);
    assert!((b.probabilities()[0] - 0.72).abs() < 1e-12);
    assert!((b.probabilities()[1] - 0.28).abs() < 1e-12);
}

fn tiny_world() -> World {
    World::from_json(
        r#"{"schema_version":1,"name":"tiny-corridor","units":"cm",
        "walls":[[[0,0],[1000,0],[1000,150],[0,150],[0,0]]],
        "start":{"x_cm":500,"y_cm":75,"heading_deg":0},
        "regions":[{"label":"goal","polygon":[[850,0],[1000,0],[1000,150],[850,150]]}]}"#,
    )
    .expect("world")
}

fn explore(world: &World, sequences: u32, episodes: u32, seed: u64) -> Dataset {
    explore_m(
        world,
        sequences,
        episodes,
        seed,
        ExploreParams::default().steps,
    )
}

fn explore_m(world: &World, sequences: u32, episodes: u32, seed: u64, steps: u32) -> Dataset {
    let params = ExploreParams {
        sequences,
        episodes,
        steps,
        ..ExploreParams::default()
    };
    let mut e = Explorer::new(world, RobotConfig::default(), params, seed).expect("explorer");
    e.run(|_, _| {});
    e.into_dataset()
}

#[test]
fn step_sequence_with_executes_the_chosen_turn_unless_avoidance_overrides() {
    let world = tiny_world();
    let params = ExploreParams {
        sequences: 40,
        ..ExploreParams::default()
    };
    let mut e = Explorer::new(&world, RobotConfig::default(), params, 1).expect("explorer");
    e.set_pose(Pose::new(300.0, 75.0, 0.0));
    assert_eq!(e.trail().len(), 1);
    let mut asked = 0;
    while let Some(i) = e.step_sequence_with(|readings| {
        assert_eq!(readings.len(), 48);
        asked += 1;
        0
    }) {
        let m = &e.dataset().meta()[i];
        // Along the corridor straight on is clear until the end wall; then avoidance turns.
        if !m.avoid {
            assert_eq!(m.action, 0);
        }
    }
    assert_eq!(asked, 40);
    assert!(e.stats().bumps == 0);
    // The random path (step_sequence) is unchanged by the refactor: same seed, same data.
    let a = explore(&world, 200, 2, 9);
    let b = explore(&world, 200, 2, 9);
    assert_eq!(a.to_csv(), b.to_csv());
}

#[test]
fn requested_turn_model_and_navigator_api() {
    let world = tiny_world();
    let data = explore(&world, 600, 4, 3);
    let learned = learn(&data, &LearnSettings::default()).expect("learn");
    let map = &learned.map;
    let region = RegionGoal::parse("goal").expect("spec");
    let goal = Goal::region(
        &world,
        &region,
        data.meta(),
        &learned.assignments,
        map.states.len() as u32,
    )
    .expect("goal")
    .hardened(0.5);
    let mut nav = Navigator::from_training(
        map,
        data.meta(),
        &learned.assignments,
        goal,
        NavSettings::default(),
    )
    .expect("navigator");
    // Step with a training sequence: the belief is a distribution, the action one of the 7.
    let a = nav.step(data.sequence(10)).expect("step");
    assert!(a < 7);
    assert!((nav.belief().iter().sum::<f64>() - 1.0).abs() < 1e-9);
    assert!(nav.turn_deg(a).is_some());
    nav.executed(11, true).expect("executed");
    nav.step(data.sequence(11)).expect("step");
    assert_eq!(nav.steps(), 2);
    assert!(nav.planned_path().is_some());
    assert!(nav.step(&[0.0; 3]).is_err(), "wrong length is an error");
    nav.reset();
    assert_eq!(nav.steps(), 0);
    assert!(!nav.declares_arrival(), "no declaration before a sequence");
    // The declare threshold is a goal mass in (0, 1].
    for bad in [0.0, 1.5, f64::NAN] {
        let settings = NavSettings {
            declare_threshold: Some(bad),
            ..NavSettings::default()
        };
        let goal = Goal::state(map.states.len() as u32, 0).expect("goal");
        assert!(Navigator::new(map, goal, settings).is_err(), "{bad}");
    }
}

#[test]
fn navigation_on_a_tiny_world_reaches_the_goal_and_beats_random_turns() {
    // m = 3: at the paper's m = 4 a sequence covers so much of this short corridor that random
    // turns reach the goal in 80-89 of 100 trials (the map in 99-100), too close to the ceiling
    // to tell the two apart. With 100 trials of 30 sequences, six (explore seed, trial seed)
    // pairs (3, 5), (4, 5), (5, 5), (3, 6), (3, 7), (6, 8) gave the map 60, 76, 81, 52, 61, 79
    // successes against random turns' 26, 26, 26, 25, 31, 17; this test pins the first.
    let world = tiny_world();
    let data = explore_m(&world, 1500, 10, 3, 3);
    let learned = learn(&data, &LearnSettings::default()).expect("learn");
    let map = &learned.map;
    let assignments = classify_all(map, &data).expect("classify");
    let config = RobotConfig::default();
    let task = NavTask {
        world: &world,
        config: &config,
        avoid: Default::default(),
        region: RegionGoal::parse("goal").expect("spec"),
        trials: TrialParams {
            trials: 100,
            budget: 30,
            ..TrialParams::default()
        },
        seed: 5,
    };
    let goal = Goal::region(
        &world,
        &task.region,
        data.meta(),
        &assignments,
        map.states.len() as u32,
    )
    .expect("goal")
    .hardened(0.5);
    // Entering the goal, as measured before the robot declared arrival.
    let passing = NavSettings {
        declare_threshold: None,
        ..NavSettings::default()
    };
    let controller =
        map_controller(map, &data, &assignments, goal.clone(), passing).expect("controller");
    let declaring =
        map_controller(map, &data, &assignments, goal, NavSettings::default()).expect("controller");
    let result = compare_navigation(
        &task,
        map,
        vec![("map".into(), controller), ("declaring".into(), declaring)],
    )
    .expect("trials");
    let map_s = result.get("map").expect("map");
    assert!(
        map_s.declaration.is_none(),
        "no declarations without a threshold"
    );
    // Declaring changes nothing about entering but that a robot declaring before it enters stops
    // there: every trial entered with declaring is entered without it in as many sequences, and
    // every trial it loses ends in a declaration outside the goal.
    let with = result.get("declaring").expect("declaring");
    for (on, off) in with.outcomes.iter().zip(&map_s.outcomes) {
        assert_eq!(on.start, off.start);
        if on.success {
            assert!(
                off.success && on.sequences == off.sequences,
                "{on:?} {off:?}"
            );
        } else if off.success {
            assert!(on.declared.is_some_and(|d| !d.inside), "{on:?}");
        }
        if let Some(d) = on.declared {
            assert!(d.goal_belief >= sonarmap_core::nav::DEFAULT_DECLARE_THRESHOLD);
            assert!(d.sequences >= on.sequences || !on.success, "{on:?}");
        }
    }
    // Measured: 89 of 100 declared, 36 of them inside (precision 0.40), and 36 entered against
    // 60 without declaring: on this short, aliased corridor the belief is often sure of the goal
    // states elsewhere, and false declarations cost 24 successes.
    let d = with.declaration.clone().expect("declarations");
    assert!(
        d.declared >= 75 && (25..=50).contains(&d.declared_inside),
        "{d:?}"
    );
    assert!(with.successes < map_s.successes, "{}", with.successes);
    let random = result.get("random").expect("random");
    assert!(
        map_s.success_rate >= 0.5 && map_s.successes >= random.successes + 20,
        "map {}/{} vs random {}/{}",
        map_s.successes,
        map_s.trials,
        random.successes,
        random.trials
    );
    // Every start is at least 3 m from the goal.
    for o in &map_s.outcomes {
        assert!(o.start.x_cm <= 850.0 - 300.0 + 1e-9, "{:?}", o.start);
    }
}

#[test]
fn history_split_navigator_api() {
    use sonarmap_core::nav::HistoryParams;
    let world = tiny_world();
    let data = explore(&world, 600, 4, 3);
    let learned = learn(&data, &LearnSettings::default()).expect("learn");
    let map = &learned.map;
    let n = map.states.len();
    let region = RegionGoal::parse("goal").expect("spec");
    let goal = Goal::region(&world, &region, data.meta(), &learned.assignments, n as u32)
        .expect("goal")
        .hardened(0.5);
    let settings = NavSettings {
        history: Some(HistoryParams::default()),
        ..NavSettings::default()
    };
    // A history split needs the training data.
    assert!(Navigator::new(map, goal.clone(), settings.clone()).is_err());
    let mut nav = Navigator::from_training(map, data.meta(), &learned.assignments, goal, settings)
        .expect("navigator");
    let split = nav.history().expect("history").n_split();
    assert!(split > n, "{split} split states for {n} states");
    assert_eq!(nav.plan().values().len(), split);
    // Before any sequence the belief is the state frequencies; after two it is a distribution
    // over the map's states (the split states summed).
    assert_eq!(nav.belief().len(), n);
    let a = nav.step(data.sequence(10)).expect("step");
    assert!(a < 7);
    nav.executed(a, false).expect("executed");
    nav.step(data.sequence(11)).expect("step");
    assert_eq!(nav.belief().len(), n);
    assert!((nav.belief().iter().sum::<f64>() - 1.0).abs() < 1e-9);
    assert!((nav.most_likely_state() as usize) < n);
    assert!(nav.expected_sequences_to_goal().is_finite());
    nav.reset();
    assert_eq!(nav.steps(), 0);
    assert_eq!(nav.belief().len(), n);
}
