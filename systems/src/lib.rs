//! Generated dynamics of every system in `descriptions/`, one module each, built by
//! `build.rs` with `dynamics-gen`. Each system implements [`dynamics_api::System`].

include!(concat!(env!("OUT_DIR"), "/systems.rs"));
