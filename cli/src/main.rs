//! `sonarmap`: the native command line over sonarmap-core.
//!
//! Every command prints one JSON object on stdout when it succeeds; progress goes to stderr;
//! errors are one line on stderr with a non-zero exit, and output files are written atomically
//! (never a partial file).

mod bench_cmd;
mod common;
mod explore_cmd;
mod import_cmd;
mod learn_cmd;
mod navigate_cmd;
mod render_cmd;
mod robot_cmd;
mod sweep_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "sonarmap",
    version,
    about = "Behaviour-based statistical maps for a sonar-ring robot"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Explore a world with the simulated robot and write the dataset of sonar sequences (CSV).
    Explore(explore_cmd::ExploreArgs),
    /// Draw a world (and optionally the trajectories of a dataset) to a PNG.
    Render(render_cmd::RenderArgs),
    /// Turn a CSV log of ring readings (one snapshot per row) into a dataset.
    Import(import_cmd::ImportArgs),
    /// Learn a map (PCA -> ISODATA states -> transition graph) from a dataset.
    Learn(learn_cmd::LearnArgs),
    /// Write the paper's figures 5-8 and summary.json for a dataset and its map.
    Report(learn_cmd::ReportArgs),
    /// Explore, learn and report in one go.
    Run(learn_cmd::RunArgs),
    /// Navigation trials to a goal region on a learned map, against random turns.
    Navigate(navigate_cmd::NavigateArgs),
    /// The experiments of docs/experiments.md: results.json and PNG plots.
    Sweep(sweep_cmd::SweepArgs),
    /// Time the headline workloads; prints each benchmark's median seconds as JSON.
    Bench(bench_cmd::BenchArgs),
    /// A real robot over a serial port (the wire protocol of docs/protocol.md): hello, scan,
    /// or explore with the simulator's behaviour into a dataset.
    Robot(robot_cmd::RobotArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Explore(a) => explore_cmd::run(a),
        Command::Render(a) => render_cmd::run(a),
        Command::Import(a) => import_cmd::run(a),
        Command::Learn(a) => learn_cmd::learn_cmd(a),
        Command::Report(a) => learn_cmd::report_cmd(a),
        Command::Run(a) => learn_cmd::run_cmd(a),
        Command::Navigate(a) => navigate_cmd::run(a),
        Command::Sweep(a) => sweep_cmd::run(a),
        Command::Bench(a) => bench_cmd::run(a),
        Command::Robot(a) => robot_cmd::run(a),
    };
    match result {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            // One line: the error and its causes.
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("sonarmap: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    //! Every flag's default is core's `Default`: a command with only its required flags runs with
    //! exactly the settings core (and the page) starts from.
    use super::*;
    use sonarmap_core::explore::{ExploreParams, RobotConfig};
    use sonarmap_core::learn::LearnSettings;
    use sonarmap_core::nav::{NavSettings, PolicyKind, TrialParams};

    fn parse(args: &[&str]) -> Command {
        let mut all = vec!["sonarmap"];
        all.extend_from_slice(args);
        match Cli::try_parse_from(all) {
            Ok(cli) => cli.command,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn explore_and_learn_defaults_are_cores() {
        let Command::Run(a) = parse(&["run", "--world", "w.json", "--out", "o"]) else {
            panic!("not run");
        };
        assert_eq!(a.explore.config(), RobotConfig::default());
        assert_eq!(a.explore.params(), ExploreParams::default());
        assert_eq!(a.explore.seed, sonarmap_core::DEFAULT_SEED);
        assert_eq!(
            a.learn.settings().expect("settings"),
            LearnSettings::default()
        );
        assert_eq!(a.learn.isodata, "manual");
    }

    #[test]
    fn every_sonar_parameter_has_a_flag() {
        let Command::Explore(a) = parse(&[
            "explore",
            "--world",
            "w.json",
            "--out",
            "o.csv",
            "--min-range-cm",
            "15",
            "--edge-echo-range-cm",
            "0",
            "--multipath",
        ]) else {
            panic!("not explore");
        };
        let s = a.opts.config().sonar;
        assert_eq!((s.min_range_cm, s.edge_echo_range_cm), (15.0, 0.0));
        assert!(s.multipath);
        s.validate().expect("valid sonar model");
    }

    #[test]
    fn import_defaults_are_cores() {
        let Command::Import(a) = parse(&[
            "import",
            "--csv",
            "log.csv",
            "--range-columns",
            "S1-S3",
            "--max-range",
            "5",
            "--bearings-deg",
            "0,-120",
            "--action-column",
            "A",
            "--out",
            "o.csv",
        ]) else {
            panic!("not import");
        };
        let d = sonarmap_core::dataset::ImportOptions::default();
        assert_eq!(a.range_unit, d.range_unit.as_str());
        assert_eq!((a.steps, a.stride), (d.steps, d.stride));
    }

    #[test]
    fn navigate_defaults_are_cores() {
        let Command::Navigate(a) = parse(&[
            "navigate",
            "--world",
            "w.json",
            "--map",
            "m.json",
            "--goal-region",
            "dead-end",
        ]) else {
            panic!("not navigate");
        };
        a.nav.check().expect("default options check");
        let policy = navigate_cmd::parse_policy(&a.policy).expect("policy");
        assert_eq!(policy, NavSettings::default().policy);
        assert_eq!(a.nav.settings(policy), NavSettings::default());
        let t = TrialParams::default();
        assert_eq!(
            (a.trials, a.budget, a.min_start_cm),
            (t.trials, t.budget, t.min_start_distance_cm)
        );
        assert_eq!(a.seed, sonarmap_core::nav::trial::DEFAULT_TRIAL_SEED);
        let mut config = RobotConfig::default();
        a.sonar.apply(&mut config);
        assert_eq!(config, RobotConfig::default());
        assert_eq!(PolicyKind::Qmdp.name(), a.policy);
    }
}
