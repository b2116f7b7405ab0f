//! The real-time controller of every linked system on a 2048-count, 1 kHz rig: `update`
//! allocates nothing over 100,000 samples (a counting global allocator), and visits more
//! than one mode; and the command line's `--rig` from exactly hanging at rest.

mod common;
#[path = "../benches/rig_loop.rs"]
mod rig_loop;

use dynamics_api::{System, Visitor};
use std::alloc::{GlobalAlloc, Layout, System as Heap};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations made by this thread (the other tests run on other threads).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { Heap.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { Heap.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { Heap.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

struct NoAlloc;

impl Visitor for NoAlloc {
    type Output = Option<(usize, [usize; 5])>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Self::Output {
        let cfg = rig_loop::config(s)?;
        let mut during = 0;
        let modes = rig_loop::run(s, &cfg, 100_000, |t, c, r| {
            let before = allocations();
            let cmd = c.update(t, r);
            during += allocations() - before;
            cmd
        });
        Some((during, modes))
    }
}

#[test]
fn update_allocates_nothing_for_any_system() {
    let mut checked = 0;
    for name in systems::REGISTRY.names {
        let Some(sys) = (systems::REGISTRY.get)(name) else {
            continue;
        };
        let Some((allocations, modes)) = sys.visit(NoAlloc) else {
            continue;
        };
        assert_eq!(
            allocations, 0,
            "{name}: {allocations} allocations in 100,000 updates"
        );
        let seen = modes.iter().filter(|&&m| m > 0).count();
        assert!(seen >= 2, "{name}: modes {modes:?}");
        checked += 1;
    }
    assert!(checked >= 7, "only {checked} systems checked");
}

fn from_rest(system: &str, rig: &str, out: Option<&str>) -> serde_json::Value {
    let mut args = vec![
        "simulate",
        system,
        "--from-rest",
        "--rig",
        rig,
        "--t-end",
        "20",
        "--json",
    ];
    if let Some(o) = out {
        args.extend_from_slice(&["--out", o]);
    }
    common::run_json(&args)
}

const RIG: &str = "rate=1000 encoder=2048 delay=1 rollout=on";

#[test]
fn from_exactly_hanging_at_rest_on_a_2048_count_rig_each_is_caught() {
    for (system, within) in [
        ("rotary-pendulum", 10.0),
        ("pendubot", 15.0),
        ("acrobot", 15.0),
        ("cart-pole", 15.0),
        ("reaction-wheel", 15.0),
        ("double-pendulum", 15.0),
    ] {
        let j = from_rest(system, RIG, None);
        let t = j["t_caught"].as_f64();
        assert!(
            t.is_some_and(|t| t <= within),
            "{system}: caught at {t:?}, not within {within} s ({})",
            j["end"]
        );
        assert_eq!(j["end"], "completed", "{system}");
    }
}

#[test]
fn a_hand_over_far_out_survives_the_observers_error_on_the_rig() {
    // The tiptoebot's best set around (37) on a 2048-count rig with the rollout: the rollout
    // hands over at 0.666 s with the arm 1 rad from the upright at 7 rad/s, judged from the
    // observer's estimate; the plant's cost doubles within 13 ms and comes back. With the
    // rollout's own lost level (`ROLLOUT_LOST_MARGIN` = 1) this start ended `fault: lost` at
    // 0.679 s.
    let j = common::run_json(&[
        "simulate",
        "tiptoebot",
        "--gains",
        "kp=45.85,23.32 kd=2.71,1.001 kc=1.165,0.09766 ke=2.2",
        "--torque-limit",
        "11",
        "--lqr-q",
        "400,400,400,3.893,3.893,3.893",
        "--lqr-r",
        "103.8,103.8",
        "--rig",
        RIG,
        "--x0",
        "3.141592653589793,3.141592653589793,-0.009049203884142945,0,0,0",
        "--t-end",
        "20",
        "--json",
    ]);
    assert_eq!(j["end"], "completed", "{}", j["fault"]);
    let t = j["t_switch"].as_f64().unwrap();
    assert!(t < 1.0, "{t}");
    assert!(j["t_caught"].as_f64().is_some(), "{j}");
    assert!(j["max_angle_after_switch"].as_f64().unwrap() < std::f64::consts::FRAC_PI_4);
}

#[test]
fn from_rest_the_rotary_pendulum_is_caught_on_the_default_rig_without_the_rollout() {
    let j = from_rest("rotary-pendulum", "rate=1000 encoder=2048 delay=1", None);
    let t = j["t_caught"].as_f64();
    assert!(
        t.is_some_and(|t| t <= 10.0),
        "caught at {t:?} ({})",
        j["end"]
    );
    assert!(j["brakings"].as_u64().unwrap() > 0);
}

#[test]
fn from_rest_the_rotary_arm_keeps_a_two_radian_travel_limit() {
    let dir = std::env::temp_dir().join(format!("ua-rig-travel-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let rig = format!("{RIG} travel=-2:2");
    let j = from_rest("rotary-pendulum", &rig, dir.to_str());
    assert_eq!(j["end"], "completed", "{j}");
    assert!(j["t_caught"].as_f64().is_some(), "{j}");
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let peak = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(peak < 2.0, "the arm reached {peak} rad");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The rotary pendulum's description with a `[rig]` table, in a fresh folder.
fn rotary_on_a_described_rig(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/systems/descriptions/rotary-pendulum.toml"
    ))
    .unwrap();
    let text = text.replace("name = \"RotaryPendulum\"", "name = \"RotaryOnARig\"");
    let text =
        format!("{text}\n[rig]\nrate = 1000\nencoder = 2048\ndelay = 1\ntravel = [[-2.0, 2.0]]\n");
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("rotary-on-a-rig.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_descriptions_rig_table_puts_its_plain_runs_on_the_rig() {
    let dir = std::env::temp_dir().join(format!("ua-rig-table-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let file = rotary_on_a_described_rig(&dir);
    let file = file.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["simulate", file, "--from-rest", "--t-end", "20", "--json"];
        args.extend_from_slice(extra);
        common::run_json(&args)
    };
    // From exactly hanging at rest only the rig's controller (its excitation) moves it.
    let on = run(&[]);
    assert!(on["t_caught"].as_f64().is_some_and(|t| t <= 10.0), "{on}");
    assert_eq!(on["end"], "completed", "{on}");
    let off = run(&["--rig", "off"]);
    assert!(off["t_caught"].is_null(), "{off}");
    // `--rig` words go on top of the table's: the same run with the table's own values.
    let same = run(&["--rig", "delay=1"]);
    assert_eq!(same["t_caught"], on["t_caught"]);
    let err = common::run_err(&["simulate", file, "--rig", "delay=1 delay=2"]);
    assert!(err.contains("given twice"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
