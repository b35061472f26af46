//! Writes the shipped body-part and hold models to a folder (default `assets/models`).
//!
//! ```text
//! cargo run -p stick-solo-render --example make_models -- assets/models
//! ```

use render::{Part, models};

fn main() -> std::io::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "assets/models".into());
    std::fs::create_dir_all(&dir)?;
    for part in Part::ALL {
        let name = part.file_name();
        let bytes = models::write_glb(&models::generate(part), name.trim_end_matches(".glb"));
        let path = std::path::Path::new(&dir).join(name);
        std::fs::write(&path, bytes)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
