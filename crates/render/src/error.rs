//! The one error type of the crate.

use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong setting up the renderer or drawing a frame.
///
/// Every variant names what is at fault: the model file, the shader file, the size.
///
/// ```
/// use render::RenderError;
/// let e = RenderError::InvalidSize { width: 0, height: 600 };
/// assert_eq!(e.to_string(), "image size 0x600 is invalid: both sides must be 1 to 8192 pixels");
/// ```
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No graphics adapter was found (not even a software one such as lavapipe).
    #[error(
        "no graphics adapter: {0} (on Linux without a GPU, install Mesa's lavapipe: mesa-vulkan-drivers)"
    )]
    NoAdapter(String),
    /// The adapter refused to open a device.
    #[error("could not open the graphics device: {0}")]
    Device(String),
    /// A model file is missing or broken.
    #[error("model {}: {message}", .path.display())]
    Model {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A shader does not compile.
    #[error("shader {file}: {message}")]
    Shader {
        /// The shader's file name.
        file: String,
        /// The compiler's message, with line and column.
        message: String,
    },
    /// The requested image or viewport size is zero or too large.
    #[error("image size {width}x{height} is invalid: both sides must be 1 to 8192 pixels")]
    InvalidSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// An image file cannot be read or written.
    #[error("image {}: {message}", .path.display())]
    ImageFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The GPU reported an error while drawing or reading back.
    #[error("graphics device error: {0}")]
    Gpu(String),
}
