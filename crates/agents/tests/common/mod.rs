//! Helpers the agents tests share.

use agents::Scenario;

/// A shipped wall from `assets/walls`, read and validated.
///
/// # Panics
/// If the file does not read: a failure of the test that asked for it.
#[allow(clippy::unwrap_used)]
pub fn wall(file: &str) -> Scenario {
    Scenario::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/walls")
            .join(file),
    )
    .unwrap()
}
