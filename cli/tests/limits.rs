//! Inputs made to exhaust memory or overflow (issue 19, the caps of `docs/formats.md` "Limits"):
//! the real binary refuses each with a one-line error naming the problem, a non-zero exit and no
//! output file. The hostile files are written here, in a temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "sonarmap-limits-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
}

/// Runs the binary; asserts a failure with exactly one line on stderr, nothing on stdout and no
/// file at `out`, and returns the line without the `sonarmap: error: ` prefix.
fn refused(args: &[&str], out: &Path) -> String {
    let o: Output = Command::new(env!("CARGO_BIN_EXE_sonarmap"))
        .args(args)
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "accepted: {args:?}\n{err}");
    assert_eq!(o.stdout.len(), 0, "{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(!out.exists(), "{} was written", out.display());
    err.trim_end()
        .strip_prefix("sonarmap: error: ")
        .unwrap_or_else(|| panic!("no prefix: {err}"))
        .to_string()
}

/// A world file whose one wall is the closed polyline `corners`, the start at `(x, y)`.
fn world(corners: &str, x: f64, y: f64) -> String {
    format!(
        r#"{{"schema_version":1,"name":"big","units":"cm","walls":[[{corners}]],"start":{{"x_cm":{x},"y_cm":{y},"heading_deg":0}}}}"#
    )
}

#[test]
fn worlds_too_large_for_the_free_space_grid_are_refused() {
    let d = tmp("world");
    let out = d.join("data.csv");

    // A 10 km square room: 4e10 cells of 5 cm (40 GB of flood fill before the cap).
    let km10 = d.join("km10.json");
    let text = world(
        "[0,0],[1000000,0],[1000000,1000000],[0,1000000],[0,0]",
        500_000.0,
        500_000.0,
    );
    assert!(text.len() <= 350, "{} bytes", text.len());
    write(&km10, &text);
    let e = refused(&["explore", "--world", s(&km10), "--out", s(&out)], &out);
    assert_eq!(
        e,
        format!(
            "{}: walls/obstacles/start: the world spans 1000000 x 1000000 cm, which needs \
             4.0000800004e10 free-space cells of 5 cm; expected at most 4194304 (2^22, e.g. a \
             102 m square room)",
            km10.display()
        )
    );

    // A wall to [1e308, 0]: the grid's size would overflow.
    let far = d.join("far.json");
    write(
        &far,
        &world("[0,0],[1e308,0],[500,400],[0,400],[0,0]", 100.0, 100.0),
    );
    let e = refused(&["explore", "--world", s(&far), "--out", s(&out)], &out);
    assert_eq!(
        e,
        format!(
            "{}: walls/obstacles/start: the world spans 1e308 x 400 cm, which needs more than \
             1.8e308 free-space cells of 5 cm; expected at most 4194304 (2^22, e.g. a 102 m \
             square room)",
            far.display()
        )
    );

    // The same refusal wherever a world is read.
    let png = d.join("w.png");
    let e = refused(&["render", "--world", s(&far), "--out", s(&png)], &png);
    assert!(e.contains("the world spans 1e308 x 400 cm"), "{e}");
}

#[test]
fn a_dataset_declaring_20000_values_per_sequence_is_refused_from_its_header() {
    let d = tmp("dataset");
    // 1,000 sensors x 20 steps; the column header and rows of that width, about 0.9 MB.
    let (sensors, steps) = (1000usize, 20usize);
    let bearings = vec!["0.0"; sensors].join(",");
    let mut text = format!(
        "# sonarmap-dataset {{\"version\":1,\"bearings_deg\":[{bearings}],\"steps\":{steps},\
         \"step_cm\":20.0,\"max_range_cm\":250.0,\"actions\":[{{\"id\":0,\"label\":\"0°\",\
         \"turn_deg\":0.0}}],\"source\":\"hostile\"}}\n\
         episode,action,avoid,x_cm,y_cm,heading_deg,region"
    );
    for k in 0..steps {
        for j in 0..sensors {
            text.push_str(&format!(",t{k}_s{j}"));
        }
    }
    text.push('\n');
    let row = format!(
        "0,0,0,,,,{}\n",
        ",1".repeat(sensors * steps).trim_start_matches(',')
    );
    while text.len() < 900_000 {
        text.push_str(&row);
    }
    assert!((900_000..1_000_000).contains(&text.len()), "{}", text.len());
    let data = d.join("wide.csv");
    write(&data, &text);

    let map = d.join("map.json");
    let e = refused(&["learn", "--data", s(&data), "--out", s(&map)], &map);
    assert_eq!(
        e,
        format!(
            "{}: line 1: 1000 sensors x 20 steps make 20000 values per sequence; expected 1 to \
             2048",
            data.display()
        )
    );
}

/// A ring log of 3 sensors (cm) and 6 rows.
const LOG: &str = "S1,S2,S3,OUTPUT\n10,20,30,Go\n11,21,31,Go\n12,22,32,Left\n\
                   13,23,33,Go\n14,24,34,Left\n15,25,35,Go\n";

/// `sonarmap import` of `log` with the given `--range-columns`, `--bearings-deg` and `--steps`.
fn import(d: &Path, columns: &str, bearings: &str, steps: &str) -> String {
    let log = d.join("log.csv");
    write(&log, LOG);
    let out = d.join("out.csv");
    let e = refused(
        &[
            "import",
            "--csv",
            s(&log),
            "--range-columns",
            columns,
            "--range-unit",
            "cm",
            "--max-range",
            "250",
            "--bearings-deg",
            bearings,
            "--action-column",
            "OUTPUT",
            "--steps",
            steps,
            "--out",
            s(&out),
        ],
        &out,
    );
    let prefix = format!("{}: ", log.display());
    e.strip_prefix(&prefix)
        .unwrap_or_else(|| panic!("the error does not name the log: {e}"))
        .to_string()
}

#[test]
fn import_refuses_huge_steps_and_spans_and_non_finite_bearings() {
    let d = tmp("import");
    assert_eq!(
        import(&d, "S1-S3", "0,-120", "4000000000"),
        "steps: expected 1 to 64, found 4000000000"
    );
    assert_eq!(
        import(&d, "S1-S4294967295", "0,-120", "4"),
        "range columns: the span S1-S4294967295 names 4294967295 columns; expected at most the \
         header's 4"
    );
    // A NaN or infinite bearing would be written as null, which no command reads back.
    assert_eq!(
        import(&d, "S1-S3", "nan,0", "4"),
        "first bearing: expected a finite number of degrees, found NaN"
    );
    assert_eq!(
        import(&d, "S1-S3", "0,-inf", "4"),
        "bearing step: expected a finite number of degrees, found -inf"
    );
    assert_eq!(
        import(&d, "S1-S3", "1e308,1e308", "4"),
        "bearings: sensor 1's bearing 1e308 + 1 x 1e308 is inf; expected a finite number of \
         degrees"
    );
}
