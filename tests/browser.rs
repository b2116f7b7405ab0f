//! The HTML report in a real browser: Debian's chromium, headless, with no network. Ignored by
//! plain `cargo test` because it needs chromium; `.ci/browser` (called by `.ci/run`) installs
//! it and runs these tests. `CHROMIUM` names the binary (default `chromium`).
//!
//! What is checked: the page loads and runs with no console output at all (so no errors);
//! after playback starts, a later screenshot differs from an earlier one inside the
//! mechanism's canvas; with the time set (`?t=`), the state the page shows in the DOM
//! (`#state` data attributes) equals the row of `timeseries.csv` at that time.

mod report_data;

use report_data::*;
use std::path::{Path, PathBuf};
use std::process::Command;

const WINDOW: (u32, u32) = (1400, 1000);

/// Runs headless chromium on `url` with `extra` flags; returns (stdout, the console lines).
fn chromium(profile: &Path, url: &str, extra: &[String]) -> (String, Vec<String>) {
    let bin = std::env::var("CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let out = Command::new("timeout")
        .arg("120")
        .arg(&bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
            "--disable-extensions",
            "--disable-background-networking",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--window-size={},{}", WINDOW.0, WINDOW.1))
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {bin}: {e}"));
    assert!(
        out.status.success(),
        "{bin} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let console = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    (String::from_utf8_lossy(&out.stdout).to_string(), console)
}

/// The DOM after `budget_ms` of virtual time.
fn dom(profile: &Path, url: &str, budget_ms: u32) -> String {
    let (out, console) = chromium(
        profile,
        url,
        &[
            "--dump-dom".into(),
            format!("--virtual-time-budget={budget_ms}"),
        ],
    );
    assert!(console.is_empty(), "console output on {url}: {console:#?}");
    assert!(
        out.contains("data-ready=\"1\""),
        "the player did not finish loading on {url}"
    );
    out
}

fn screenshot(profile: &Path, url: &str, budget_ms: u32, png: &Path) -> Image {
    let (_, console) = chromium(
        profile,
        url,
        &[
            format!("--screenshot={}", png.display()),
            format!("--virtual-time-budget={budget_ms}"),
        ],
    );
    assert!(console.is_empty(), "console output on {url}: {console:#?}");
    Image::read(png)
}

/// The value of attribute `name` of the first element that has `marker` in its start tag.
fn attr(dom: &str, marker: &str, name: &str) -> String {
    let at = dom
        .find(marker)
        .unwrap_or_else(|| panic!("no `{marker}` in the DOM"));
    let tag_start = dom[..at].rfind('<').unwrap();
    let tag = &dom[tag_start..tag_start + dom[tag_start..].find('>').unwrap()];
    let key = format!("{name}=\"");
    let s = tag
        .find(&key)
        .unwrap_or_else(|| panic!("no {name} in {tag}"))
        + key.len();
    tag[s..s + tag[s..].find('"').unwrap()].to_string()
}

struct Image {
    w: usize,
    h: usize,
    rgb: Vec<[u8; 3]>,
}

impl Image {
    fn read(path: &Path) -> Image {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let ch = info.color_type.samples();
        let rgb = buf[..info.buffer_size()]
            .chunks_exact(ch)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        Image {
            w: info.width as usize,
            h: info.height as usize,
            rgb,
        }
    }

    fn px(&self, x: usize, y: usize) -> [u8; 3] {
        self.rgb[y * self.w + x]
    }
}

/// `(left, top, width, height)` of the mechanism's canvas, as the page reports it.
fn stage(dom: &str) -> [usize; 4] {
    let v: Vec<usize> = attr(dom, "data-stage", "data-stage")
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    [v[0], v[1], v[2], v[3]]
}

/// Pixels of the stage that differ between two screenshots, and the dark pixels of each.
fn compare(a: &Image, b: &Image, st: [usize; 4]) -> (usize, usize, usize) {
    assert!(
        a.w >= st[0] + st[2] && a.h >= st[1] + st[3],
        "the stage is outside the screenshot"
    );
    let dark = |p: [u8; 3]| p.iter().map(|&c| c as u32).sum::<u32>() < 300;
    let (mut diff, mut da, mut db) = (0, 0, 0);
    for y in st[1]..st[1] + st[3] {
        for x in st[0]..st[0] + st[2] {
            let (p, q) = (a.px(x, y), b.px(x, y));
            diff += usize::from(p != q);
            da += usize::from(dark(p));
            db += usize::from(dark(q));
        }
    }
    (diff, da, db)
}

fn report(name: &str, system: &str, t_end: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let html = dir.join("report.html");
    run_ok(&[
        "simulate",
        system,
        "--switch",
        "box",
        "--t-end",
        t_end,
        "--out",
        dir.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
        "--json",
    ]);
    (dir, html)
}

#[test]
#[ignore = "needs chromium; run by .ci/browser"]
fn tiptoebot_report_plays_and_shows_the_csv_state() {
    let (dir, html) = report("browser-tiptoebot", "tiptoebot", "4");
    let profile = dir.join("profile");
    let url = format!("file://{}", html.display());
    let page = std::fs::read_to_string(&html).unwrap();
    let (frame_t, _) = frames(&embedded(&page));
    let rows = csv_states(&dir.join("timeseries.csv"), 6);

    // The slider at given times: the page shows the last frame at or before it, and that
    // state is the CSV's row at the frame's time (the later row when an event doubles it).
    for want in [0.0, 0.377, 1.5, 3.25] {
        let d = dom(&profile, &format!("{url}?t={want}"), 500);
        let t: f64 = attr(&d, "id=\"state\"", "data-t").parse().unwrap();
        let x: Vec<f64> = attr(&d, "id=\"state\"", "data-x")
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        let last = *frame_t.iter().rev().find(|&&f| f <= want).unwrap();
        assert_eq!(t, last, "at t = {want} the page shows the frame at {t}");
        let row = rows
            .iter()
            .rev()
            .find(|r| same_t(t, r.0))
            .expect("a CSV row at the frame's time");
        assert!(
            same_state(&x, &row.1),
            "t = {t}: page {x:?} vs CSV {:?}",
            row.1
        );
    }

    // Playback: the clock moves, and the drawing changes where the mechanism is.
    let play = format!("{url}?play&clock=tick");
    let d = dom(&profile, &play, 1500);
    let t: f64 = attr(&d, "id=\"state\"", "data-t").parse().unwrap();
    assert!(
        t > 1.0 && t < 2.0,
        "after 1.5 s of playback the page is at t = {t}"
    );
    let st = stage(&d);
    let a = screenshot(&profile, &play, 300, &dir.join("early.png"));
    let b = screenshot(&profile, &play, 2500, &dir.join("late.png"));
    let (diff, da, db) = compare(&a, &b, st);
    assert!(
        da > 300 && db > 300,
        "the mechanism is not drawn ({da}, {db} dark pixels)"
    );
    assert!(
        diff > 500,
        "only {diff} pixels of the mechanism changed during playback"
    );
}

#[test]
#[ignore = "needs chromium; run by .ci/browser"]
fn rotary_pendulum_report_draws_in_3d_without_errors() {
    let (dir, html) = report("browser-rotary", "rotary-pendulum", "6");
    let profile = dir.join("profile");
    let url = format!("file://{}?play&clock=tick", html.display());
    let d = dom(&profile, &url, 1000);
    let st = stage(&d);
    let a = screenshot(&profile, &url, 200, &dir.join("early.png"));
    let b = screenshot(&profile, &url, 3000, &dir.join("late.png"));
    let (diff, da, db) = compare(&a, &b, st);
    assert!(
        da > 200 && db > 200,
        "the mechanism is not drawn ({da}, {db} dark pixels)"
    );
    assert!(diff > 200, "only {diff} pixels changed");
}
