//! The generated source of every description, pinned with insta. A change in the generator
//! shows up here as a readable diff (`cargo insta review` to accept it).

#[test]
fn generated_source_of_every_system() {
    let dir = format!("{}/systems/descriptions", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 9);
    for f in files {
        let stem = f.file_stem().unwrap().to_str().unwrap().to_string();
        let text = std::fs::read_to_string(&f).unwrap();
        // The real path: a `[urdf]` description reads its URDF file relative to it.
        let g = dynamics_gen::generate(&f.display().to_string(), &text).unwrap();
        insta::assert_snapshot!(stem, g.code);
    }
}
