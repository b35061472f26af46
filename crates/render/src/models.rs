//! Body-part and hold models: glTF binary (`.glb`) files loaded with the `gltf` crate,
//! and the generator that wrote the shipped ones in `assets/models/`.
//!
//! Every model is a flat mesh in the xy plane (z is ignored) with a per-vertex shade in
//! its `COLOR_0` red channel (1 is lit, lower is shadowed); the renderer multiplies the
//! shade by the part's colour, so one mesh serves every climber and energy level.
//!
//! Each part has a unit frame that the renderer stretches onto the body:
//! - [`Part::Link`] and [`Part::Torso`] run from x = 0 (the joint nearer the body) to
//!   x = 1, and from y = -0.5 to 0.5 across: they are scaled by length and thickness.
//! - [`Part::Head`], [`Part::Hand`], [`Part::Joint`], [`Part::Foot`] and [`Part::Hold`]
//!   are centred on the origin with a size of about one unit.
//!
//! ```
//! use render::{Models, Part};
//! let models = Models::builtin();
//! let link = models.mesh(Part::Link);
//! assert!(link.indices.len() % 3 == 0 && !link.indices.is_empty());
//! // Writing a model and reading it back gives the same mesh.
//! let bytes = render::models::write_glb(link, "link");
//! let back = render::models::parse_glb(&bytes, "link.glb".as_ref())?;
//! assert_eq!(&back, link);
//! # Ok::<(), render::RenderError>(())
//! ```

use std::f32::consts::TAU;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::RenderError;

/// The parts the renderer draws from models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    /// One link of a limb.
    Link,
    /// The torso, from neck to tail.
    Torso,
    /// The head.
    Head,
    /// A hand (a free end that grips holds).
    Hand,
    /// A foot.
    Foot,
    /// A joint between links.
    Joint,
    /// A hold on the wall: a stone.
    Hold,
}

impl Part {
    /// Every part, in the order the renderer draws them.
    pub const ALL: [Part; 7] = [
        Part::Hold,
        Part::Link,
        Part::Torso,
        Part::Joint,
        Part::Head,
        Part::Hand,
        Part::Foot,
    ];

    /// The part's file name in the models folder.
    ///
    /// ```
    /// assert_eq!(render::Part::Torso.file_name(), "torso.glb");
    /// ```
    #[must_use]
    pub fn file_name(self) -> &'static str {
        match self {
            Part::Link => "link.glb",
            Part::Torso => "torso.glb",
            Part::Head => "head.glb",
            Part::Hand => "hand.glb",
            Part::Foot => "foot.glb",
            Part::Joint => "joint.glb",
            Part::Hold => "hold.glb",
        }
    }

    pub(crate) fn index(self) -> usize {
        Self::ALL
            .iter()
            .position(|&p| p == self)
            .unwrap_or_default()
    }
}

/// A flat triangle mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions in the part's unit frame.
    pub positions: Vec<[f32; 2]>,
    /// Per-vertex shade, 0 to 1.
    pub shade: Vec<f32>,
    /// Triangles, three indices each.
    pub indices: Vec<u32>,
}

/// One mesh per [`Part`].
#[derive(Debug, Clone, PartialEq)]
pub struct Models {
    meshes: Vec<Mesh>,
}

impl Models {
    /// Loads every part's `.glb` file from `dir` (the shipped ones are in
    /// `assets/models/`).
    ///
    /// # Errors
    /// [`RenderError::Model`] naming the first file that is missing or broken.
    pub fn load(dir: impl AsRef<Path>) -> Result<Self, RenderError> {
        let dir = dir.as_ref();
        let meshes = Part::ALL
            .iter()
            .map(|p| {
                let path = dir.join(p.file_name());
                let bytes = std::fs::read(&path).map_err(|e| RenderError::Model {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                parse_glb(&bytes, &path)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { meshes })
    }

    /// The models the generator makes, without reading any file (the same meshes as the
    /// shipped files).
    #[must_use]
    pub fn builtin() -> Self {
        Self {
            meshes: Part::ALL.iter().map(|&p| generate(p)).collect(),
        }
    }

    /// The mesh of a part.
    #[must_use]
    pub fn mesh(&self, part: Part) -> &Mesh {
        &self.meshes[part.index()]
    }
}

/// Reads the first triangle primitive of the first mesh of a `.glb` file.
///
/// # Errors
/// [`RenderError::Model`] naming `path` when the bytes are not glTF, hold no triangle mesh,
/// lack positions, or hold non-finite or out-of-range data.
pub fn parse_glb(bytes: &[u8], path: &Path) -> Result<Mesh, RenderError> {
    let fail = |message: String| RenderError::Model {
        path: PathBuf::from(path),
        message,
    };
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| fail(format!("not a glTF file: {e}")))?;
    let blob = gltf.blob.as_deref();
    let mesh = gltf
        .meshes()
        .next()
        .ok_or_else(|| fail("the file holds no mesh".into()))?;
    let primitive = mesh
        .primitives()
        .find(|p| p.mode() == gltf::mesh::Mode::Triangles)
        .ok_or_else(|| fail("the mesh has no triangle primitive".into()))?;
    let reader = primitive.reader(|buffer| match buffer.source() {
        gltf::buffer::Source::Bin => blob,
        gltf::buffer::Source::Uri(_) => None,
    });
    let positions: Vec<[f32; 2]> = reader
        .read_positions()
        .ok_or_else(|| fail("the mesh has no POSITION data in the file's binary chunk".into()))?
        .map(|p| [p[0], p[1]])
        .collect();
    if positions.is_empty() {
        return Err(fail("the mesh has no vertices".into()));
    }
    if let Some(i) = positions
        .iter()
        .position(|p| !p[0].is_finite() || !p[1].is_finite())
    {
        return Err(fail(format!("vertex {i} has a non-finite position")));
    }
    let shade: Vec<f32> = match reader.read_colors(0) {
        Some(c) => c.into_rgb_f32().map(|c| c[0].clamp(0.0, 1.0)).collect(),
        None => vec![1.0; positions.len()],
    };
    if shade.len() != positions.len() {
        return Err(fail(format!(
            "{} colours for {} vertices",
            shade.len(),
            positions.len()
        )));
    }
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if indices.is_empty() || !indices.len().is_multiple_of(3) {
        return Err(fail(format!(
            "{} indices do not make whole triangles",
            indices.len()
        )));
    }
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(fail(format!(
            "index {i} is past the {} vertices",
            positions.len()
        )));
    }
    Ok(Mesh {
        positions,
        shade,
        indices,
    })
}

/// Writes a mesh as a glTF binary file: positions (z = 0), the shade as `COLOR_0` grey,
/// and 16-bit indices.
#[must_use]
pub fn write_glb(mesh: &Mesh, name: &str) -> Vec<u8> {
    let n = mesh.positions.len();
    let mut bin = Vec::new();
    let (mut min, mut max) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in &mesh.positions {
        for (k, &c) in [p[0], p[1], 0.0].iter().enumerate() {
            bin.extend_from_slice(&c.to_le_bytes());
            min[k] = min[k].min(c);
            max[k] = max[k].max(c);
        }
    }
    let colors_at = bin.len();
    for &s in &mesh.shade {
        for c in [s, s, s] {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let indices_at = bin.len();
    for &i in &mesh.indices {
        bin.extend_from_slice(&(i as u16).to_le_bytes());
    }
    let indices_len = bin.len() - indices_at;
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut json = String::new();
    let _ = write!(
        json,
        concat!(
            r#"{{"asset":{{"version":"2.0","generator":"stick-solo render::models"}},"#,
            r#""scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"name":"{name}"}}],"#,
            r#""meshes":[{{"name":"{name}","primitives":[{{"attributes":{{"POSITION":0,"COLOR_0":1}},"indices":2,"mode":4}}]}}],"#,
            r#""buffers":[{{"byteLength":{blen}}}],"#,
            r#""bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{plen},"target":34962}},"#,
            r#"{{"buffer":0,"byteOffset":{coff},"byteLength":{plen},"target":34962}},"#,
            r#"{{"buffer":0,"byteOffset":{ioff},"byteLength":{ilen},"target":34963}}],"#,
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[{x0},{y0},{z0}],"max":[{x1},{y1},{z1}]}},"#,
            r#"{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}},"#,
            r#"{{"bufferView":2,"componentType":5123,"count":{ni},"type":"SCALAR"}}]}}"#
        ),
        name = name,
        blen = bin.len(),
        plen = n * 12,
        coff = colors_at,
        ioff = indices_at,
        ilen = indices_len,
        n = n,
        ni = mesh.indices.len(),
        x0 = min[0],
        y0 = min[1],
        z0 = min[2],
        x1 = max[0],
        y1 = max[1],
        z1 = max[2],
    );
    while !json.len().is_multiple_of(4) {
        json.push(' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json.as_bytes());
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A shaded fan: a lit centre and a darker rim along `outline` (one triangle per rim
/// point), for parts drawn by the thousand.
fn flat_fan(center: [f32; 2], outline: &[[f32; 2]]) -> Mesh {
    let n = outline.len() as u32;
    let mut mesh = Mesh::default();
    mesh.positions.push(center);
    mesh.shade.push(1.0);
    for p in outline {
        mesh.positions.push(*p);
        mesh.shade.push(0.6);
    }
    for i in 0..n {
        mesh.indices.extend_from_slice(&[0, 1 + i, 1 + (i + 1) % n]);
    }
    mesh
}

/// A shaded fan: a lit centre, a mid ring and a darker rim along `outline`.
fn fan(center: [f32; 2], outline: &[[f32; 2]]) -> Mesh {
    let n = outline.len() as u32;
    let mut mesh = Mesh::default();
    // The highlight sits up and to the left of the centre: light from the top left.
    let extent = outline
        .iter()
        .map(|p| (p[0] - center[0]).abs().max((p[1] - center[1]).abs()))
        .fold(0.0f32, f32::max);
    let hi = [center[0] - 0.15 * extent, center[1] + 0.15 * extent];
    mesh.positions.push(hi);
    mesh.shade.push(1.0);
    for p in outline {
        mesh.positions
            .push([hi[0] + 0.6 * (p[0] - hi[0]), hi[1] + 0.6 * (p[1] - hi[1])]);
        mesh.shade.push(0.86);
    }
    for p in outline {
        mesh.positions.push(*p);
        mesh.shade.push(0.55);
    }
    for i in 0..n {
        let j = (i + 1) % n;
        let (m0, m1, r0, r1) = (1 + i, 1 + j, 1 + n + i, 1 + n + j);
        mesh.indices
            .extend_from_slice(&[0, m0, m1, m0, r0, r1, m0, r1, m1]);
    }
    mesh
}

/// Points on a superellipse of half-axes `a`, `b` and exponent `e` (2 is an ellipse,
/// larger is boxier).
fn superellipse(center: [f32; 2], a: f32, b: f32, e: f32, n: usize) -> Vec<[f32; 2]> {
    (0..n)
        .map(|i| {
            let t = i as f32 / n as f32 * TAU;
            let (s, c) = t.sin_cos();
            [
                center[0] + a * c.signum() * c.abs().powf(2.0 / e),
                center[1] + b * s.signum() * s.abs().powf(2.0 / e),
            ]
        })
        .collect()
}

/// The shipped model of a part.
///
/// ```
/// use render::{models::generate, Part};
/// let hold = generate(Part::Hold);
/// // A stone: roughly a unit across, centred on the origin.
/// let r = hold.positions.iter().map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt()).fold(0.0, f32::max);
/// assert!(r > 0.4 && r < 0.65);
/// ```
#[must_use]
pub fn generate(part: Part) -> Mesh {
    match part {
        Part::Link => flat_fan([0.45, 0.12], &superellipse([0.5, 0.0], 0.5, 0.5, 3.5, 14)),
        Part::Torso => fan([0.5, 0.0], &superellipse([0.5, 0.0], 0.5, 0.5, 2.6, 20)),
        Part::Head => fan([0.0, 0.0], &superellipse([0.0, 0.0], 0.5, 0.5, 2.0, 18)),
        Part::Joint => flat_fan([-0.1, 0.1], &superellipse([0.0, 0.0], 0.5, 0.5, 2.0, 12)),
        Part::Hand => flat_fan([-0.1, 0.1], &superellipse([0.0, 0.0], 0.5, 0.42, 2.4, 10)),
        Part::Foot => flat_fan([0.0, 0.06], &superellipse([0.1, 0.0], 0.6, 0.28, 2.8, 12)),
        Part::Hold => {
            // An irregular stone: radii from a fixed sequence, so the file never changes.
            let n = 9;
            let outline: Vec<[f32; 2]> = (0..n)
                .map(|i| {
                    let t = i as f32 / n as f32 * TAU;
                    let wobble = ((i * 7919 + 13) % 17) as f32 / 17.0;
                    let r = 0.42 + 0.12 * wobble;
                    [r * t.cos() * 1.1, r * t.sin() * 0.92]
                })
                .collect();
            // A light from the top left: the centre vertex sits up and to the left.
            flat_fan([-0.08, 0.08], &outline)
        }
    }
}
