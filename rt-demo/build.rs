//! Generates the rotary pendulum and the tiptoebot from their descriptions into `OUT_DIR`,
//! with `dynamics-gen`'s build-script front end as `systems/build.rs` does, for a `no_std`
//! crate (`Config::std(false)`: no `System::parameters`, which allocates, and no registry).

fn main() {
    if let Err(e) = dynamics_gen::Config::new()
        .only(["rotary-pendulum", "tiptoebot"])
        .std(false)
        .compile_dir(std::path::Path::new("../systems/descriptions"))
    {
        eprintln!("{e}");
        std::process::exit(1);
    }
}
