//! The shipped models: every one loads, matches the generator, and broken files are named.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use render::{Models, Part, RenderError, models};

fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models")
}

#[test]
fn every_shipped_model_loads_and_is_what_the_generator_writes() {
    let loaded = Models::load(shipped()).unwrap();
    assert_eq!(loaded, Models::builtin());
    for part in Part::ALL {
        let on_disk = std::fs::read(shipped().join(part.file_name())).unwrap();
        let name = part.file_name().trim_end_matches(".glb");
        assert!(
            on_disk == models::write_glb(&models::generate(part), name),
            "{} differs from the generator: run `cargo run -p stick-solo-render --example make_models`",
            part.file_name()
        );
        let mesh = loaded.mesh(part);
        assert!(mesh.indices.len() >= 3 && mesh.indices.len().is_multiple_of(3));
        assert!(mesh.shade.iter().all(|s| (0.0..=1.0).contains(s)));
    }
}

fn dir_with(part: Part, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "stick-solo-models-{}-{}",
        std::process::id(),
        part.file_name()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    for p in Part::ALL {
        std::fs::copy(shipped().join(p.file_name()), dir.join(p.file_name())).unwrap();
    }
    std::fs::write(dir.join(part.file_name()), bytes).unwrap();
    dir
}

#[test]
fn a_broken_model_gives_an_error_naming_the_file() {
    let dir = dir_with(Part::Torso, b"this is not a glb file");
    let err = Models::load(&dir).unwrap_err();
    assert!(matches!(&err, RenderError::Model { path, .. } if path.ends_with("torso.glb")));
    assert!(err.to_string().contains("torso.glb"), "{err}");
    assert!(err.to_string().contains("not a glTF file"), "{err}");

    // A valid file whose indices point past its vertices.
    let mut mesh = models::generate(Part::Head);
    mesh.indices[4] = 9_999;
    let dir = dir_with(Part::Head, &models::write_glb(&mesh, "head"));
    let err = Models::load(&dir).unwrap_err().to_string();
    assert!(
        err.contains("head.glb") && err.contains("index 9999"),
        "{err}"
    );

    // A truncated file.
    let good = models::write_glb(&models::generate(Part::Foot), "foot");
    let dir = dir_with(Part::Foot, &good[..good.len() / 2]);
    let err = Models::load(&dir).unwrap_err().to_string();
    assert!(err.contains("foot.glb"), "{err}");
}

#[test]
fn a_missing_model_names_the_file() {
    let dir = std::env::temp_dir().join(format!("stick-solo-no-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let err = Models::load(&dir).unwrap_err();
    assert!(
        matches!(&err, RenderError::Model { path, .. } if path.ends_with("hold.glb")),
        "{err}"
    );
}

#[test]
fn every_shader_validates_and_a_broken_one_is_named() {
    for (file, source) in render::SHADERS {
        render::check_shader(file, source).unwrap();
    }
    let broken = render::SHADERS[1]
        .1
        .replace("let alpha", "let alpha: vec3<f32>");
    let err = render::check_shader("capsule.wgsl", &broken).unwrap_err();
    assert!(matches!(&err, RenderError::Shader { file, .. } if file == "capsule.wgsl"));
    assert!(err.to_string().starts_with("shader capsule.wgsl:"), "{err}");
}
