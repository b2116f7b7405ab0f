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
    // The summary and the Theorem 2 report are tables.
    assert!(page.contains("<h2>Theorem 2</h2>\n<table>"));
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
