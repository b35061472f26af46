//! The wgpu renderer of stick-solo: the wall, holds, obstacles, overlays, agents from
//! glTF body parts, and particles, drawn into any texture view or an offscreen image.
//!
//! Not yet written: it will read the `agents` crate's state and never change it.
