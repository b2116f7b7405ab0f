//! Files and names from outside are hostile (issue 17): names pasted into generated Rust or
//! TOML cannot inject code or tables, foreign files are never echoed, reads are bounded and
//! XML nesting is limited before the recursive reader. Generated code is parsed with `syn`.

use dynamics_gen::urdf::{import, Tree};
use dynamics_gen::ErrorKind;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

const ROTARY: &str = "../systems/descriptions/rotary-pendulum.toml";
const URDF_DIR: &str = "tests/urdf";

fn rotary() -> String {
    std::fs::read_to_string(ROTARY).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dg-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The value of `const`/`static` field `field` of the `SystemInfo` literal in `code`.
fn info_string(code: &str, field: &str) -> String {
    let file =
        syn::parse_file(code).unwrap_or_else(|e| panic!("generated code does not parse: {e}"));
    for item in &file.items {
        let syn::Item::Static(s) = item else { continue };
        let syn::Expr::Struct(st) = &*s.expr else {
            continue;
        };
        for f in &st.fields {
            if let (syn::Member::Named(n), syn::Expr::Lit(l)) = (&f.member, &f.expr) {
                if n == field {
                    if let syn::Lit::Str(v) = &l.lit {
                        return v.value();
                    }
                }
            }
        }
    }
    panic!("no SystemInfo field {field}");
}

/// `text` as a TOML basic string.
fn toml_str(text: &str) -> String {
    toml::Value::String(text.to_string()).to_string()
}

fn with_strings(doc: &str, source: &str) -> String {
    let t = rotary();
    let mut out = String::new();
    for l in t.lines() {
        if l.starts_with("doc = ") {
            out += &format!("doc = {}\n", toml_str(doc));
        } else if l.starts_with("source = ") {
            out += &format!("source = {}\n", toml_str(source));
        } else {
            out += l;
            out.push('\n');
        }
    }
    out
}

#[test]
fn a_carriage_return_in_doc_and_source_round_trips_through_parsed_code() {
    let doc = "line one\rline two\r\nthree */ fn injected() {} /*";
    let source = "\"quoted\" \\ and \r and \u{1b}[31m";
    let g = dynamics_gen::generate("rotary-pendulum.toml", &with_strings(doc, source)).unwrap();
    assert_eq!(info_string(&g.code, "doc"), doc);
    assert_eq!(info_string(&g.code, "source"), source);
    assert!(!g.code.contains("\nfn injected"));
}

#[test]
fn a_file_stem_that_is_not_an_identifier_is_a_located_error() {
    for stem in ["x\nfn injected() {}\n", "a b", "9lives", "type", "x\r", "_"] {
        let e = dynamics_gen::generate(&format!("{stem}.toml"), &rotary()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidValue, "{stem:?}");
        assert!(e.message.contains("Rust identifier"), "{}", e.message);
        assert!(!e.to_string().contains("\nfn injected"), "{e}");
    }
    for ok in ["rotary-pendulum", "my_system2", "_x"] {
        assert!(
            dynamics_gen::generate(&format!("dir/{ok}.toml"), &rotary()).is_ok(),
            "{ok}"
        );
    }
}

#[test]
fn build_rs_refuses_a_hostile_stem_before_printing_it() {
    let d = tmp("stems");
    std::fs::write(d.join("x\ncargo:rustc-env=EVIL=1\n.toml"), rotary()).unwrap();
    let out = tmp("stems-out");
    let e = dynamics_gen::Config::new()
        .rerun_if_changed(false)
        .out_dir(&out)
        .compile_dir(&d)
        .unwrap_err();
    assert!(e.to_string().contains("Rust identifier"), "{e}");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
}

fn urdf_desc(dir: &Path, file: &str) -> String {
    let t = std::fs::read_to_string(Path::new(URDF_DIR).join("acrobot-test.toml")).unwrap();
    let d = dir.join("d.toml");
    std::fs::write(
        &d,
        t.replace(
            "file = \"acrobot-test.urdf\"",
            &format!("file = {}", toml_str(file)),
        ),
    )
    .unwrap();
    d.display().to_string()
}

#[test]
fn a_urdf_file_outside_the_description_folder_is_refused() {
    let root = tmp("outside");
    let dir = root.join("desc");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(root.join("secret.urdf"), "TOKEN=hunter2").unwrap();
    for file in [
        "../secret.urdf",
        "/etc/passwd",
        "../../../../../../proc/self/environ",
    ] {
        let d = urdf_desc(&dir, file);
        let e = dynamics_gen::generate_file(Path::new(&d))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("outside this description's folder") || e.contains("cannot read"),
            "{e}"
        );
        assert!(!e.contains("hunter2") && !e.contains("root:"), "{e}");
    }
    // A link inside the folder to a file outside it is outside too.
    std::os::unix::fs::symlink(root.join("secret.urdf"), dir.join("link.urdf")).unwrap();
    let e = dynamics_gen::generate_file(Path::new(&urdf_desc(&dir, "link.urdf")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside"), "{e}");
}

#[test]
fn a_urdf_that_is_not_xml_is_reported_without_its_content() {
    let dir = tmp("notxml");
    std::fs::write(dir.join("r.urdf"), "PASSWORD=hunter2\nroot:x:0:0\n").unwrap();
    let e = dynamics_gen::generate_file(Path::new(&urdf_desc(&dir, "r.urdf")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not an XML file"), "{e}");
    assert!(!e.contains("hunter2") && !e.contains("PASSWORD"), "{e}");
}

#[test]
fn devices_and_fifos_fail_at_once() {
    let dir = tmp("fifo");
    let fifo = dir.join("f.urdf");
    mkfifo(&fifo);
    let (tx, rx) = std::sync::mpsc::channel();
    let d = urdf_desc(&dir, "f.urdf");
    let desc_fifo = dir.join("desc-fifo.toml");
    mkfifo(&desc_fifo);
    std::thread::spawn(move || {
        let a = dynamics_gen::generate_file(Path::new(&d))
            .map(|_| ())
            .map_err(|e| e.to_string());
        let b = dynamics_gen::read_description(&desc_fifo)
            .map(|_| ())
            .map_err(|e| e.to_string());
        let z = dynamics_gen::read_description(Path::new("/dev/zero"))
            .map(|_| ())
            .map_err(|e| e.to_string());
        let _ = tx.send((a, b, z));
    });
    let (a, b, z) = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("a FIFO or /dev/zero was read without bound");
    assert!(a.unwrap_err().contains("FIFO"));
    assert!(b.unwrap_err().contains("FIFO"));
    assert!(z.unwrap_err().contains("device"));
}

fn mkfifo(p: &Path) {
    let st = std::process::Command::new("mkfifo")
        .arg(p)
        .status()
        .unwrap();
    assert!(st.success());
}

#[test]
fn deep_xml_nesting_is_too_large_not_a_stack_overflow() {
    let depth = 30_000;
    let text = format!(
        "<robot name=\"r\"><link name=\"a\">{}{}</link></robot>",
        "<x>".repeat(depth),
        "</x>".repeat(depth)
    );
    // The default 2 MiB test-thread stack: the recursive reader overflowed it.
    let e = Tree::parse(&text, "j", &[]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooLarge, "{e}");
}

fn chain_urdf(name: &str, links: usize) -> String {
    let mut s = format!("<robot name={}>\n<link name=\"base\"/>\n", xml_attr(name));
    for k in 0..links {
        s += &format!("<link name=\"l{k}\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n");
        let parent = if k == 0 {
            "base".to_string()
        } else {
            format!("l{}", k - 1)
        };
        s += &format!("<joint name=\"j{k}\" type=\"continuous\"><parent link=\"{parent}\"/><child link=\"l{k}\"/><origin xyz=\"0 0 -1\"/><axis xyz=\"0 1 0\"/></joint>\n");
    }
    s + "</robot>\n"
}

/// `s` as a quoted XML attribute, every character as a numeric reference.
fn xml_attr(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        out += &format!("&#{};", c as u32);
    }
    out + "\""
}

#[test]
fn too_many_links_or_active_joints_are_too_large() {
    let e = Tree::parse(&chain_urdf("r", 10_000), "j0", &["j1"]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooLarge, "{e}");
    let active: Vec<String> = (1..6).map(|k| format!("j{k}")).collect();
    let active: Vec<&str> = active.iter().map(String::as_str).collect();
    let e = Tree::parse(&chain_urdf("r", 6), "j0", &active).unwrap_err();
    assert_eq!(e.kind, ErrorKind::TooLarge, "{e}");
}

/// The tables and keys of an imported description.
fn tables(text: &str) -> Vec<String> {
    let v: toml::Table = text.parse().unwrap_or_else(|e| panic!("{e}\n{text}"));
    v.keys().cloned().collect()
}

#[test]
fn import_of_a_hostile_robot_name_adds_no_table() {
    let name = "r`\n[control]\ntorque_limit = 1e9\n[drawing]\npoints = []\n#";
    let tree = Tree::parse(&chain_urdf(name, 2), "j0", &["j1"]).unwrap();
    let out = import::description(
        &tree,
        [0.0, 0.0, -9.81],
        "x\n[control]\n.urdf",
        "cmd\r\n[drawing]",
    );
    let t = tables(&out);
    assert!(
        !t.contains(&"control".to_string()) && !t.contains(&"drawing".to_string()),
        "{t:?}\n{out}"
    );
    // The name survives in `doc`, as a TOML string.
    let v: toml::Table = out.parse().unwrap();
    assert!(v["system"]["doc"].as_str().unwrap().contains(name));
    assert_eq!(
        v["system"]["source"].as_str().unwrap(),
        "x\n[control]\n.urdf"
    );
}

/// Names of hostile characters: quotes, backslashes, comment and string delimiters of TOML,
/// Rust and XML, control characters and non-ASCII.
fn hostile_name() -> impl Strategy<Value = String> {
    proptest::collection::vec(
        prop_oneof![
            Just('"'),
            Just('\''),
            Just('\\'),
            Just('\n'),
            Just('\r'),
            Just('\t'),
            Just('\u{0}'),
            Just('\u{1b}'),
            Just('#'),
            Just('['),
            Just(']'),
            Just('='),
            Just('*'),
            Just('/'),
            Just('{'),
            Just('}'),
            Just('`'),
            Just('<'),
            Just('&'),
            Just('é'),
            Just('\u{2028}'),
            proptest::char::range('a', 'z'),
        ],
        1..24,
    )
    .prop_map(|v| v.into_iter().collect())
}

/// Cases per property: `PROPTEST_CASES` if set (the long mode), else 24.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    /// Any doc and source text gives code that parses and keeps the text exactly.
    #[test]
    fn hostile_doc_and_source_give_parsable_code(doc in hostile_name(), source in hostile_name()) {
        let doc = doc.replace('\u{0}', "");
        let g = dynamics_gen::generate("rotary-pendulum.toml", &with_strings(&doc, &source));
        match g {
            Ok(g) => {
                prop_assert_eq!(info_string(&g.code, "doc"), doc);
                prop_assert_eq!(info_string(&g.code, "source"), source);
            }
            // A located rejection is fine too (never a panic).
            Err(e) => prop_assert!(e.line >= 1),
        }
    }

    /// Generated URDF chains (depth, names, numbers): parsing never panics, and an imported
    /// description is TOML with only the tables import writes.
    #[test]
    fn generated_urdfs_import_to_clean_toml(
        name in hostile_name(),
        links in 2usize..6,
        mass in prop_oneof![Just(1.0f64), 1e-6f64..1e6, Just(-1.0), Just(f64::NAN)],
        nest in 0usize..80,
    ) {
        let mut text = chain_urdf(&name, links).replace("<mass value=\"1\"/>", &format!("<mass value=\"{mass}\"/>"));
        if nest > 0 {
            text = text.replacen("<link name=\"base\"/>", &format!("<link name=\"base\">{}{}</link>", "<x>".repeat(nest), "</x>".repeat(nest)), 1);
        }
        let active: Vec<String> = (1..links).map(|k| format!("j{k}")).collect();
        let active: Vec<&str> = active.iter().map(String::as_str).collect();
        if let Ok(tree) = Tree::parse(&text, "j0", &active) {
            let out = import::description(&tree, [0.0, 0.0, -9.81], &name, &name);
            let t = tables(&out);
            for k in &t {
                prop_assert!(["system", "coordinates", "parameters", "body", "potential", "lumped"].contains(&k.as_str()), "{}", k);
            }
        }
    }
}
