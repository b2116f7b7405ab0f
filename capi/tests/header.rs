//! The checked-in header `include/underactuated.h` is the one cbindgen generates from
//! `src/lib.rs` now (build.rs writes it into `OUT_DIR`). `UPDATE_HEADER=1 cargo test -p
//! underactuated-capi --test header` rewrites the checked-in copy.

const FRESH: &str = include_str!(concat!(env!("OUT_DIR"), "/underactuated.h"));

#[test]
fn the_checked_in_header_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/include/underactuated.h");
    if std::env::var_os("UPDATE_HEADER").is_some() {
        std::fs::create_dir_all(concat!(env!("CARGO_MANIFEST_DIR"), "/include")).unwrap();
        std::fs::write(path, FRESH).unwrap();
    }
    let checked_in = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        checked_in == FRESH,
        "capi/include/underactuated.h is not the header cbindgen generates from capi/src/lib.rs; regenerate it with UPDATE_HEADER=1 cargo test -p underactuated-capi --test header"
    );
}

#[test]
fn the_header_names_the_functions_of_the_issue() {
    for f in [
        "ua_controller *ua_controller_new(const char *system,",
        "int ua_controller_reset(ua_controller *c, double t0, const double *q);",
        "int ua_controller_update(ua_controller *c,",
        "int ua_controller_fault(const ua_controller *c, char *buf, size_t len);",
        "ua_plant *ua_plant_new(const char *system,",
        "int ua_plant_step(ua_plant *p, double dt, const double *u, double *q, double *qdot);",
        "void ua_controller_free(ua_controller *c);",
        "void ua_plant_free(ua_plant *p);",
    ] {
        assert!(FRESH.contains(f), "the header lacks `{f}`:\n{FRESH}");
    }
}
