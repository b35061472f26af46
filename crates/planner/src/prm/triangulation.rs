//! The adapter to spade: the vertex type the triangulation holds, point conversions, and
//! the presort that saves spade's bulk load its own sort.

use glam::Vec2;
use spade::{HasPosition, Point2};

use super::MilestoneId;

/// A milestone in the triangulation: spade renumbers its own handles on removal, so the
/// stable id travels in the vertex.
#[derive(Debug, Clone, Copy)]
pub(super) struct Vertex {
    pub(super) position: Point2<f64>,
    pub(super) id: MilestoneId,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

pub(super) fn point(p: Vec2) -> Point2<f64> {
    Point2::new(f64::from(p.x), f64::from(p.y))
}

/// The inverse of [`point`] (exact for the points it made).
#[expect(clippy::cast_possible_truncation, reason = "the f64 came from an f32")]
pub(super) fn vec2(p: Point2<f64>) -> Vec2 {
    Vec2::new(p.x as f32, p.y as f32)
}

/// Puts `vertices` in the order spade's bulk load sorts them into, so that its own sort
/// finds them sorted in one pass: it orders by squared distance from the mean position,
/// farthest first, then by `x` and `y`, and computes the distance in every comparison,
/// which here is done once per vertex. The mean depends on the summation order, so the
/// sort is repeated until the mean of the sorted vertices is the one they are sorted by
/// (at once, in practice). The triangulation is the same whatever order spade gets;
/// this only saves time.
pub(super) fn presort_for_spade(vertices: &mut Vec<Vertex>) {
    // spade's arithmetic, operation for operation.
    let mean = |vertices: &[Vertex]| {
        let (mut x, mut y) = (0.0_f64, 0.0_f64);
        for v in vertices {
            x += v.position.x;
            y += v.position.y;
        }
        let scale = 1.0 / vertices.len() as f64;
        (x * scale, y * scale)
    };
    // A total order on floats that agrees with `<` for all but -0.0 and 0.0.
    let ordered = |f: f64| {
        let bits = f.to_bits();
        if bits >> 63 == 1 {
            !bits
        } else {
            bits | 1 << 63
        }
    };
    let mut center = mean(vertices);
    // Sorted by the distance alone, a short key; runs of equal distances (rare) are then
    // put in order by position.
    let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(vertices.len());
    for _ in 0..4 {
        keyed.clear();
        keyed.extend(vertices.iter().enumerate().map(|(i, v)| {
            let (dx, dy) = (center.0 - v.position.x, center.1 - v.position.y);
            let d2 = dx * dx + dy * dy;
            (!d2.to_bits(), i as u32)
        }));
        keyed.sort_unstable();
        let position = |k: &(u64, u32)| {
            let p = vertices[k.1 as usize].position;
            (ordered(p.x), ordered(p.y), k.1)
        };
        for run in keyed.chunk_by_mut(|x, y| x.0 == y.0) {
            if run.len() > 1 {
                run.sort_unstable_by_key(position);
            }
        }
        *vertices = keyed.iter().map(|k| vertices[k.1 as usize]).collect();
        let again = mean(vertices);
        if again == center {
            break;
        }
        center = again;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    /// The presort must leave the vertices in spade's own bulk-load order (its key, with
    /// the mean it computes), or spade sorts them again.
    #[test]
    fn presort_matches_spades_order() {
        let mut rng = Pcg64::seed_from_u64(3);
        for n in [1, 2, 3, 50, 5000] {
            let mut vertices: Vec<Vertex> = (0..n)
                .map(|i| Vertex {
                    position: point(Vec2::new(
                        rng.random_range(-100.0..100.0),
                        rng.random_range(-30.0..70.0),
                    )),
                    id: MilestoneId(i),
                })
                .collect();
            presort_for_spade(&mut vertices);
            let (mut x, mut y) = (0.0_f64, 0.0_f64);
            for v in &vertices {
                x += v.position.x;
                y += v.position.y;
            }
            let scale = 1.0 / f64::from(n);
            let center = Point2::new(x * scale, y * scale);
            let key = |v: &Vertex| {
                let d2 = center.distance_2(v.position);
                (std::cmp::Reverse(d2), v.position.x, v.position.y)
            };
            assert!(
                vertices.is_sorted_by(|a, b| key(a)
                    .partial_cmp(&key(b))
                    .is_some_and(std::cmp::Ordering::is_le)),
                "{n} vertices"
            );
        }
    }
}
