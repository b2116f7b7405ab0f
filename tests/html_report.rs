//! The HTML report: the data it embeds are the run's (checked against the CSV files of the
//! same run), it is self-contained, and the main job's report stays small.

mod report_data;

use report_data::*;
use serde_json::Value;

/// Text that would make a browser fetch something, or a link to the network.
const FETCHES: [&str; 7] = [
    "http://", "https://", " src=", " href=", "@import", "url(", "fetch(",
];

fn assert_self_contained(page: &str) {
    for bad in FETCHES {
        assert!(!page.contains(bad), "the report contains `{bad}`");
    }
    assert_eq!(
        page.matches("<script").count(),
        2,
        "one data and one code script"
    );
}

#[test]
fn short_tiptoebot_report_embeds_the_csv_rows_and_the_events() {
    let dir = scratch("html-short");
    let html = dir.join("report.html");
    run_ok(&[
        "simulate",
        "tiptoebot",
        "--t-end",
        "3",
        "--out",
        dir.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
    ]);
    let page = std::fs::read_to_string(&html).unwrap();
    assert_self_contained(&page);
    let data = embedded(&page);
    assert_eq!(data["system"], "tiptoebot");
    assert_eq!(data["coords"], serde_json::json!(["th2", "th3", "th1"]));
    // The drawing: base, m1, m2, m3 joined in a chain; joints at m1, m2 and the base.
    let d = &data["drawing"];
    assert_eq!(d["dim"], 2);
    assert_eq!(d["segments"], serde_json::json!([[0, 1], [1, 2], [2, 3]]));
    assert_eq!(d["joints"], serde_json::json!([1, 2, 0]));

    // Every frame is a row of timeseries.csv (the first 10 s hold every sample), in order.
    let (t, x) = frames(&data);
    let rows = csv_states(&dir.join("timeseries.csv"), 6);
    assert_eq!(t[0], 0.0);
    assert!(same_t(*t.last().unwrap(), rows.last().unwrap().0));
    let mut r = 0;
    for (k, (tk, xk)) in t.iter().zip(&x).enumerate() {
        while r < rows.len() && !(same_t(*tk, rows[r].0) && same_state(xk, &rows[r].1)) {
            r += 1;
        }
        assert!(
            r < rows.len(),
            "frame {k} (t = {tk}) is not a later CSV row"
        );
        r += 1;
    }
    // Points of each frame: the links keep their lengths l1 = l2 = l3 = 0.6 m (i16 rounding).
    let scale = d["scale"].as_f64().unwrap();
    let pts: Vec<f64> = base64_i16(&data["frames"]["points"])
        .iter()
        .map(|v| *v as f64 * scale)
        .collect();
    assert_eq!(pts.len(), t.len() * 4 * 2);
    for f in pts.chunks_exact(8) {
        for s in 0..3 {
            let l =
                ((f[2 * s + 2] - f[2 * s]).powi(2) + (f[2 * s + 3] - f[2 * s + 1]).powi(2)).sqrt();
            assert!((l - 0.6).abs() < 4.0 * scale, "link {s} has length {l}");
        }
    }

    // Every event is in the page at its exact time.
    let (_, ev) = csv(&dir.join("events.csv"));
    let et: Vec<f64> = data["events"]["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(et.len(), ev.len());
    assert!(ev.iter().any(|r| r[1] == "braking"));
    for (e, row) in et.iter().zip(&ev) {
        let want: f64 = row[0].parse().unwrap();
        assert!((e - want).abs() <= 1e-15 * want.abs(), "{e} vs {want}");
        assert_eq!(
            data["events"]["kind"][et.iter().position(|x| x == e).unwrap()],
            row[1]
        );
        // Every sample the run recorded at the event (the CSV keeps them all) is a frame.
        let need = rows.iter().filter(|r| same_t(*e, r.0)).count().max(1);
        assert!(
            t.iter()
                .filter(|x| (*x - e).abs() <= 1e-12 * e.max(1.0))
                .count()
                >= need,
            "{} at {e} without its frames",
            row[1]
        );
    }
    // The first braking stops both active joints.
    let first = ev.iter().position(|r| r[1] == "braking").unwrap();
    assert_eq!(data["events"]["joints"][first], serde_json::json!([0, 1]));
}

fn base64_i16(v: &Value) -> Vec<i16> {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD
        .decode(v.as_str().unwrap())
        .unwrap()
        .chunks_exact(2)
        .map(|c| i16::from_le_bytes([c[0], c[1]]))
        .collect()
}

#[test]
fn main_job_report_is_small_and_decimated() {
    // The tiptoebot's whole run of the main job (2476 s, 4025 brakings), without CSV files.
    let dir = scratch("html-main");
    let html = dir.join("report.html");
    run_ok(&[
        "simulate",
        "tiptoebot",
        "--switch",
        "box",
        "--html",
        html.to_str().unwrap(),
        "--json",
    ]);
    let page = std::fs::read_to_string(&html).unwrap();
    assert_self_contained(&page);
    assert!(page.len() < 2_000_000, "{} bytes", page.len());
    let data = embedded(&page);
    let (t, _) = frames(&data);
    let events = data["events"]["t"].as_array().unwrap().len();
    assert!(events > 4000, "{events} events");
    // About 10,000 frames chosen by motion and time, plus two per event.
    let extra = t.len() as i64 - 2 * events as i64;
    assert!(
        (9_000..=11_000).contains(&extra),
        "{} frames, {events} events",
        t.len()
    );
    assert!(t.windows(2).all(|w| w[0] <= w[1]));
    // The summary and the Theorem 2 report are tables; the brakings' energy jumps are
    // summarized (count, first and last, min and max), the whole list behind a toggle.
    assert!(page.contains("<h2>Theorem 2</h2>\n<table>"));
    let de: Vec<f64> = data["events"]["kind"]
        .as_array()
        .unwrap()
        .iter()
        .zip(data["events"]["dE"].as_array().unwrap())
        .filter(|(k, _)| *k == "braking")
        .map(|(_, v)| v.as_f64().unwrap())
        .collect();
    let row = format!(
        "<th>braking_dE</th><td><span class=\"list-summary\">{} values: first ",
        de.len()
    );
    let at = page.find(&row).unwrap_or_else(|| panic!("no `{row}`"));
    let cell = &page[at..at + page[at..].find("</td>").unwrap()];
    let number = |key: &str| -> f64 {
        let s = cell.find(key).unwrap() + key.len();
        cell[s..]
            .split([',', ';', '<'])
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (lo, hi) = de
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    // The events' dE are rounded to 4 digits, the summary's to 6.
    for (key, want) in [
        ("first ", de[0]),
        ("last ", de[de.len() - 1]),
        ("min ", lo),
        ("max ", hi),
    ] {
        let got = number(key);
        assert!(
            (got - want).abs() <= 1e-3 * want.abs(),
            "{key}{got} vs {want}"
        );
    }
    let toggle = format!("<details><summary>all {}</summary>", de.len());
    let list = &cell[cell.find(&toggle).expect("the toggle")..];
    assert_eq!(list.matches(", ").count() + 1, de.len());
    let summary =
        &page[page.find("<h2>Summary</h2>").unwrap()..page.find("<h2>Theorem 2</h2>").unwrap()];
    assert!(
        summary.matches("<tr>").count() < 60,
        "the summary has {} rows",
        summary.matches("<tr>").count()
    );
    assert!(page.contains("(iii) V(0) &lt; min V*"));
}

#[test]
fn rotary_pendulum_report_draws_spatially() {
    let dir = scratch("html-rotary");
    let html = dir.join("r.html");
    run_ok(&[
        "simulate",
        "rotary-pendulum",
        "--t-end",
        "5",
        "--html",
        html.to_str().unwrap(),
        "--json",
    ]);
    let page = std::fs::read_to_string(&html).unwrap();
    assert_self_contained(&page);
    let data = embedded(&page);
    assert_eq!(data["drawing"]["dim"], 3);
    assert_eq!(data["drawing"]["up"], serde_json::json!([0.0, 0.0, 1.0]));
}

/// `--gif`: an animated GIF of the first seconds, 20 frames per second of simulated time.
#[test]
fn gif_of_the_rotary_pendulum_is_animated() {
    let dir = scratch("gif-rotary");
    let gif = dir.join("r.gif");
    run_ok(&[
        "simulate",
        "rotary-pendulum",
        "--t-end",
        "2",
        "--gif",
        gif.to_str().unwrap(),
        "--json",
    ]);
    let bytes = std::fs::read(&gif).unwrap();
    assert!(bytes.starts_with(b"GIF89a"), "not a GIF");
    // One graphic control extension per frame: 2 s at 20 fps.
    let frames = bytes
        .windows(3)
        .filter(|w| w == &[0x21, 0xF9, 0x04])
        .count();
    assert!((35..=45).contains(&frames), "{frames} frames");
    assert!(bytes.len() < 2 << 20, "{} bytes", bytes.len());
}

/// The drawing's points of every frame, `dim` coordinates each (m).
fn frame_points(data: &Value) -> Vec<Vec<[f64; 3]>> {
    let d = &data["drawing"];
    let (dim, n) = (
        d["dim"].as_u64().unwrap() as usize,
        d["points"].as_array().unwrap().len(),
    );
    let scale = d["scale"].as_f64().unwrap();
    base64_i16(&data["frames"]["points"])
        .chunks_exact(dim * n)
        .map(|f| {
            f.chunks_exact(dim)
                .map(|p| std::array::from_fn(|k| p.get(k).map_or(0.0, |&v| v as f64 * scale)))
                .collect()
        })
        .collect()
}

/// The acrobot from its URDF: joints are points (the shoulder at the base, the elbow one
/// link along), the links are segments between them, and every frame puts them where the
/// URDF's kinematics do at that frame's state; a braking of the elbow flashes on the elbow.
#[test]
fn acrobot_urdf_report_joins_its_joints_where_the_kinematics_put_them() {
    let dir = scratch("html-acrobot-urdf");
    let html = dir.join("a.html");
    run_ok(&[
        "simulate",
        "acrobot-urdf",
        "--controller",
        "level-set",
        "--t-end",
        "20",
        "--html",
        html.to_str().unwrap(),
        "--json",
    ]);
    let data = embedded(&std::fs::read_to_string(&html).unwrap());
    let d = &data["drawing"];
    let names: Vec<&str> = d["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["base", "elbow", "lower"]);
    assert_eq!(d["points"][1]["kind"], "joint");
    assert_eq!(d["segments"], serde_json::json!([[0, 1], [1, 2]]));
    // Coordinates [elbow, shoulder]: the elbow's joint is point 1, the shoulder's the base.
    assert_eq!(d["joints"], serde_json::json!([1, 0]));
    let tol = 3.0 * d["scale"].as_f64().unwrap();
    let (t, x) = frames(&data);
    let pts = frame_points(&data);
    assert_eq!(pts.len(), t.len());
    let near = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() <= tol);
    for (p, x) in pts.iter().zip(&x) {
        // The URDF: both joints turn about -y; link 1 reaches the elbow at 1 m, link 2's
        // centre of mass is 1 m past the elbow; angles from +x towards +z.
        let (el, sh) = (x[0], x[1]);
        let elbow = [sh.cos(), 0.0, sh.sin()];
        let lower = [elbow[0] + (sh + el).cos(), 0.0, elbow[2] + (sh + el).sin()];
        assert!(near(p[0], [0.0; 3]), "{p:?}");
        assert!(near(p[1], elbow), "elbow {:?} vs {elbow:?} at {x:?}", p[1]);
        assert!(near(p[2], lower), "lower {:?} vs {lower:?} at {x:?}", p[2]);
    }
    let kinds = data["events"]["kind"].as_array().unwrap();
    let brakings: Vec<usize> = (0..kinds.len())
        .filter(|&e| kinds[e] == "braking")
        .collect();
    assert!(!brakings.is_empty(), "no braking in 20 s");
    for e in brakings {
        assert_eq!(data["events"]["joints"][e], serde_json::json!([0]));
    }
}

/// The double pendulum's upright is q2 = 0: the passive angle is plotted in [-2pi, 0) while
/// swinging, the same angle as the state's, and it jumps only over the upright.
#[test]
fn passive_angle_is_plotted_about_the_systems_own_upright() {
    let dir = scratch("html-double-pendulum");
    let html = dir.join("dp.html");
    run_ok(&[
        "simulate",
        "double-pendulum",
        // At rest 1.2 rad from the upright, past the horizontal on the side the resets cut.
        "--x0",
        "0,1.2,0,0",
        // The description's law (Spong's): the plot is what is checked.
        "--switch",
        "box",
        "--t-end",
        "10",
        "--html",
        html.to_str().unwrap(),
        "--json",
    ]);
    let data = embedded(&std::fs::read_to_string(&html).unwrap());
    assert_eq!(data["upright"], serde_json::json!([0.0, 0.0]));
    let (_, x) = frames(&data);
    let turns = {
        use base64::Engine as _;
        base64::engine::general_purpose::STANDARD
            .decode(data["frames"]["q2_turns"].as_str().unwrap())
            .unwrap()
    };
    let tau = 2.0 * std::f64::consts::PI;
    let y: Vec<f64> = x
        .iter()
        .zip(&turns)
        .map(|(x, &k)| x[1] + tau * f64::from(k as i8))
        .collect();
    let mode = {
        use base64::Engine as _;
        base64::engine::general_purpose::STANDARD
            .decode(data["frames"]["mode"].as_str().unwrap())
            .unwrap()
    };
    assert_eq!(turns.len(), x.len());
    let mut raw_jumps = 0;
    for k in 0..y.len() {
        if mode[k] != 2 {
            assert!((-tau - 1e-6..1e-6).contains(&y[k]), "frame {k}: {}", y[k]);
        }
        raw_jumps += usize::from(k > 0 && (x[k][1] - x[k - 1][1]).abs() > std::f64::consts::PI);
        if k > 0 && (y[k] - y[k - 1]).abs() > std::f64::consts::PI {
            let top = |v: f64| v.abs().min((v + tau).abs()) < 0.5;
            assert!(
                top(y[k]) && top(y[k - 1]),
                "a jump at frame {k}: {} to {}",
                y[k - 1],
                y[k]
            );
        }
    }
    // The resets keep q2 in [-3pi/2, pi/2], so the state jumps where this system swings past
    // the horizontal; the plot does not.
    assert!(raw_jumps > 0, "the run never swings past the horizontal");
}

#[test]
fn the_summary_shows_objects_as_tables_and_the_sect_4_2_bound_as_check_gains_words_it() {
    // The rotary pendulum with the paper's gains (48): the Sect. 4.2 bound is not met while
    // (i) holds, which check-gains calls "sufficient only", not a failure.
    let dir = scratch("html-words");
    let html = dir.join("r.html");
    run_ok(&[
        "simulate",
        "rotary-pendulum",
        "--t-end",
        "2",
        "--html",
        html.to_str().unwrap(),
    ]);
    let page = std::fs::read_to_string(&html).unwrap();
    let summary =
        &page[page.find("<h2>Summary</h2>").unwrap()..page.find("<h2>Theorem 2</h2>").unwrap()];
    // No raw JSON object: the basin, the weights and the switching rule are tables of their own.
    for raw in ["{", "}", "&quot;", "\":"] {
        assert!(!summary.contains(raw), "raw JSON `{raw}` in the summary");
    }
    let basin = &summary[summary.find("<th>basin</th>").expect("a basin row")..];
    let basin = &basin[..basin.find("</table>").expect("the basin's table")];
    assert!(
        basin.starts_with("<th>basin</th><td><table class=\"nested\"><tr><th>")
            && basin.contains("<tr><th>rho</th><td>")
            && basin.contains("<tr><th>half_widths</th><td>"),
        "{basin}"
    );
    // The bound's row says what check-gains says, and is not marked as a failure.
    let check = run_ok(&["check-gains", "rotary-pendulum"]);
    let line = check
        .lines()
        .find(|l| l.contains("Sect. 4.2 bound"))
        .expect("check-gains prints the bound");
    let (name, verdict) = (
        "(i) Sect. 4.2 bound (sufficient only)",
        "not met (this alone does not fail (i))",
    );
    assert!(line.contains(name) && line.ends_with(verdict), "{line}");
    let theorem = &page[page.find("<h2>Theorem 2</h2>").unwrap()..];
    let row = &theorem[theorem.find(name).expect("the bound's row")..];
    let row = &row[..row.find("</tr>").unwrap()];
    assert!(
        row.contains(&format!("<span class=\"muted\">{verdict}</span>")),
        "{row}"
    );
    assert!(
        !row.contains("class=\"no\"") && !row.contains("fails"),
        "{row}"
    );
}

#[test]
fn a_rig_runs_report_says_what_the_rig_was_and_what_it_did() {
    let dir = scratch("html-rig");
    let html = dir.join("report.html");
    run_ok(&[
        "simulate",
        "pendubot",
        "--from-rest",
        "--rig",
        "rate=500 encoder=4096 delay=2 travel=-1:1",
        "--mismatch",
        "m2=+5%",
        "--t-end",
        "8",
        "--out",
        dir.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
    ]);
    let page = std::fs::read_to_string(&html).unwrap();
    assert_self_contained(&page);
    let rig = &page[page.find("<h2>Rig</h2>").unwrap()..page.find("<h2>Theorem 2</h2>").unwrap()];
    for want in [
        "<th>rate</th><td>500 Hz (a period of 2 ms)</td>",
        "4096 counts (0.00153398 rad), 4096 counts (0.00153398 rad)",
        "<th>delay</th><td>2 sample(s), 4 ms</td>",
        "observer on the model, bandwidth 20 Hz",
        "<th>travel of active joint 1</th><td>[-1, 1]; the run&#39;s range [",
        "<th>excitation from rest</th><td>on</td>",
        "The plant is not the model",
    ] {
        assert!(rig.contains(want), "no `{want}` in {rig}");
    }
    // The run's range is the recorded shoulder's.
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let max = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(max < 1.0, "{max}");
    // Without a rig the section says so.
    let plain = dir.join("plain.html");
    run_ok(&[
        "simulate",
        "pendubot",
        "--t-end",
        "1",
        "--out",
        dir.join("plain").to_str().unwrap(),
        "--html",
        plain.to_str().unwrap(),
    ]);
    let page = std::fs::read_to_string(&plain).unwrap();
    assert!(page.contains("No rig: the controller read the exact state"));
}
