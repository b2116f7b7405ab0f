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
    // The paper's law (it brakes; the acrobot's description chooses Spong's, which does not).
    run_ok(&[
        "simulate",
        system,
        "--controller",
        "level-set",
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

/// Numbers `a b c;d e f;...` of a data attribute, one vector per point.
fn point_list(dom: &str, name: &str) -> Vec<Vec<f64>> {
    attr(dom, "id=\"mechanism\"", name)
        .split(';')
        .map(|p| p.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
#[ignore = "needs chromium; run by .ci/browser"]
fn acrobot_urdf_frame_draws_segments_between_its_joints() {
    let (dir, html) = report("browser-acrobot-urdf", "acrobot-urdf", "20");
    let profile = dir.join("profile");
    let data = embedded(&std::fs::read_to_string(&html).unwrap());
    let scale = data["drawing"]["scale"].as_f64().unwrap();
    let segments: Vec<[usize; 2]> =
        serde_json::from_value(data["drawing"]["segments"].clone()).unwrap();
    assert_eq!(segments, [[0, 1], [1, 2]]);
    // At a braking of the elbow (the only active joint).
    let kinds = data["events"]["kind"].as_array().unwrap();
    let e = (0..kinds.len())
        .find(|&e| kinds[e] == "braking")
        .expect("a braking in 20 s");
    let tb = data["events"]["t"][e].as_f64().unwrap();
    let url = format!("file://{}?t={tb:?}", html.display());
    let d = dom(&profile, &url, 500);
    let x: Vec<f64> = attr(&d, "id=\"state\"", "data-x")
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let world = point_list(&d, "data-world");
    let screen = point_list(&d, "data-screen");
    // The points drawn are the joints where the URDF's kinematics put them at the state shown:
    // the shoulder at the base, the elbow 1 m along link 1, link 2's centre of mass 1 m on.
    let (el, sh) = (x[0], x[1]);
    let want = [
        [0.0, 0.0, 0.0],
        [sh.cos(), 0.0, sh.sin()],
        [sh.cos() + (sh + el).cos(), 0.0, sh.sin() + (sh + el).sin()],
    ];
    for (p, w) in world.iter().zip(&want) {
        for k in 0..3 {
            assert!(
                (p[k] - w[k]).abs() <= 3.0 * scale,
                "drawn {p:?}, kinematics {w:?}"
            );
        }
    }
    // Seen from the side (the links move in the x-z plane): both links have the same screen
    // length per metre, to the view's pitch.
    let len = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let k1 = len(&screen[0], &screen[1]) / len(&world[0], &world[1]);
    let k2 = len(&screen[1], &screen[2]) / len(&world[1], &world[2]);
    assert!((k1 / k2 - 1.0).abs() < 0.03, "{k1} vs {k2} px/m");
    // The screenshot has each segment dark along its inside, from joint to joint.
    let st = stage(&d);
    let img = screenshot(&profile, &url, 500, &dir.join("braking.png"));
    let at = |p: &[f64]| (st[0] as f64 + p[0], st[1] as f64 + p[1]);
    let dark = |x: f64, y: f64| {
        let (x, y) = (x.round() as usize, y.round() as usize);
        (y - 1..=y + 1).any(|y| {
            (x - 1..=x + 1).any(|x| img.px(x, y).iter().map(|&c| c as u32).sum::<u32>() < 300)
        })
    };
    for [a, b] in segments {
        let ((xa, ya), (xb, yb)) = (at(&screen[a]), at(&screen[b]));
        for s in [0.25, 0.4, 0.5, 0.6, 0.75] {
            let (px, py) = (xa + s * (xb - xa), ya + s * (yb - ya));
            assert!(
                dark(px, py),
                "segment {a}-{b} is not drawn at ({px:.0}, {py:.0})"
            );
        }
    }
    // The braking flashes on the elbow, not on the shoulder (the passive joint at the base).
    let orange = |x: f64, y: f64, r: f64| {
        let mut n = 0;
        for yy in (y - r) as usize..=(y + r) as usize {
            for xx in (x - r) as usize..=(x + r) as usize {
                let [pr, pg, pb] = img.px(xx, yy);
                // The ring's colour, (224, 102, 27), not the red x axis (192, 57, 43) blended.
                n += usize::from(pr.abs_diff(224) < 25 && pg.abs_diff(102) < 30 && pb < 60);
            }
        }
        n
    };
    let (ex, ey) = at(&screen[1]);
    let (bx, by) = at(&screen[0]);
    assert!(orange(ex, ey, 20.0) > 20, "no flash on the elbow");
    if len(&screen[0], &screen[1]) > 45.0 {
        assert_eq!(orange(bx, by, 20.0), 0, "a flash on the base");
    }
}
