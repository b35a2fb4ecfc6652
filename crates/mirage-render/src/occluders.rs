//! What shadow and sky-occlusion rays are traced against.
//!
//! [`Triangles`] is a set of triangles in a BVH (`obvhs`' CWBVH), stored in its leaf order so
//! that a traversal reads them in sequence, with the segment of a ray inside their box.
//!
//! [`ConvexParts`] are the mesh's convex parts: connected sets of triangles (a hill, a dome,
//! a rock) with every vertex on one side of every face's plane. A ray that leaves such a part
//! on its outer side cannot meet the part again, so each part keeps the few *other* triangles
//! a ray leaving it may meet inside its region — its box grown by the sky-occlusion reach
//! and swept up toward the sun — in a small [`Triangles`] of its own. A shadow or occlusion
//! ray from the part that stays inside the region is traced against those alone, not through
//! the part's own hundreds of triangles around its start (on the road demo, every ray from
//! its hills).

use glam::Vec3A;
use nalgebra::Vector3;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::{CwBvh, builder::build_cwbvh_from_tris};
use obvhs::ray::{Ray, RayHit, safe_inverse};
use obvhs::triangle::Triangle;
use std::collections::HashMap;
use std::time::Duration;

/// How far off its surface a shadow ray starts, m (the triangles are single precision).
pub const SHADOW_BIAS_M: f64 = 2e-3;
/// How far a shadow ray looks for what hides the sun, m.
pub const SHADOW_REACH_M: f64 = 20_000.0;
/// How far a sky-occlusion ray looks, m: what is farther hides too little sky to matter.
pub const OCCLUSION_REACH_M: f64 = 30.0;

/// Triangles in a BVH, in its leaf order; `slot[t]` is where triangle `t` of the list they
/// were made from lies.
pub struct Triangles {
    pub bvh: CwBvh,
    pub ordered: Vec<Triangle>,
    pub slot: Vec<u32>,
}

impl Triangles {
    /// The BVH over `tris`; `None` for none.
    pub fn new(tris: &[Triangle]) -> Option<Triangles> {
        if tris.is_empty() {
            return None;
        }
        let bvh = build_cwbvh_from_tris(
            tris,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let ordered: Vec<Triangle> = bvh
            .primitive_indices
            .iter()
            .map(|&t| tris[t as usize])
            .collect();
        let mut slot = vec![0; tris.len()];
        for (k, &t) in bvh.primitive_indices.iter().enumerate() {
            slot[t as usize] = k as u32;
        }
        Some(Triangles { bvh, ordered, slot })
    }

    /// The ray from `a` along the unit `dir` for `len` metres, over the part inside the
    /// triangles' box (widened by a millimetre), if it meets the box.
    pub fn clipped_ray(&self, a: &Vector3<f64>, dir: &Vector3<f64>, len: f64) -> Option<Ray> {
        let (origin, direction) = (v3a(a), v3a(dir));
        let inv = Vec3A::new(
            safe_inverse(direction.x),
            safe_inverse(direction.y),
            safe_inverse(direction.z),
        );
        let pad = Vec3A::splat(1e-3);
        let ta = (self.bvh.total_aabb.min - pad - origin) * inv;
        let tb = (self.bvh.total_aabb.max + pad - origin) * inv;
        let t0 = ta.min(tb).max_element().max(0.0);
        let t1 = ta.max(tb).min_element().min(len as f32);
        if t0 > t1 {
            return None;
        }
        // A hair past the end, so that a triangle exactly at a joint between two segments is
        // found by one of them.
        Some(Ray {
            origin,
            direction,
            inv_direction: inv,
            tmin: t0 * (1.0 - 1e-6),
            tmax: t1 * (1.0 + 1e-6) + 1e-4,
        })
    }

    /// Whether any triangle lies on `ray` (the traversal stops at the first).
    pub fn any_hit(&self, ray: Ray) -> bool {
        !self
            .bvh
            .ray_traverse_miss(ray, |ray, id| self.ordered[id].intersect(ray))
    }

    /// The nearest triangle on `ray` (its index in the list the set was made from) and its
    /// distance.
    pub fn first_hit(&self, ray: Ray) -> Option<(usize, f64)> {
        let mut hit = RayHit::none();
        self.bvh
            .ray_traverse(ray, &mut hit, |ray, id| self.ordered[id].intersect(ray))
            .then(|| {
                let t = self.bvh.primitive_indices[hit.primitive_id as usize] as usize;
                (t, hit.t as f64)
            })
    }
}

/// Fewest and most triangles a convex part may have: smaller ones cost a ray little, and the
/// convexity test of a larger one (every vertex against every face) would cost the build more
/// than its rays save.
const PART_TRIANGLES: std::ops::RangeInclusive<usize> = 64..=8192;
/// Most parts kept (the largest first): each scans the whole mesh for its neighbours.
const MAX_PARTS: usize = 64;
/// Most vertex-against-face tests the convexity checks of one mesh may take (about a tenth
/// of a second); the largest components are tested first.
const CONVEXITY_TESTS: usize = 50_000_000;
/// How far a vertex may lie in front of a face's plane, m, and the part still count as
/// convex: a quarter of the lift a ray's start gets off its surface, so that a ray leaving
/// the part outward starts in front of every one of its triangles (the single-precision
/// vertices of the demos' hills, 4–9 km out, stray from their faces' planes by
/// 0.15–0.37 mm).
const SLACK_M: f64 = SHADOW_BIAS_M / 4.0;

/// A convex part: the region its outward rays are traced in, and the other triangles there.
struct Part {
    region: Aabb,
    neighbours: Option<Triangles>,
}

/// The mesh's convex parts (see the module's notes).
#[derive(Default)]
pub struct ConvexParts {
    /// Per mesh triangle: its part and its unit normal out of the part; `None` off every
    /// part.
    of: Vec<Option<(u32, Vec3A)>>,
    parts: Vec<Part>,
}

impl ConvexParts {
    /// The convex parts of `tris`, whose outward rays are shadow rays toward the unit `sun`
    /// (within `sun_radius` radians of it) or occlusion rays of up to `reach` metres, inside
    /// the box `bounds` that holds every triangle.
    pub fn new(
        tris: &[Triangle],
        bounds: &Aabb,
        sun: &Vector3<f64>,
        sun_radius: f64,
        reach: f64,
    ) -> ConvexParts {
        let mut of = vec![None; tris.len()];
        let mut candidates: Vec<Vec<usize>> = components(tris)
            .into_iter()
            .filter(|c| PART_TRIANGLES.contains(&c.len()))
            .collect();
        candidates.sort_by_key(|c| std::cmp::Reverse(c.len()));
        let (mut tests, mut copies) = (CONVEXITY_TESTS, tris.len());
        let mut parts = Vec::new();
        for members in candidates {
            // A closed mesh has about half as many vertices as faces.
            let cost = members.len() * members.len() / 2;
            if parts.len() == MAX_PARTS || cost > tests {
                continue;
            }
            tests -= cost;
            let Some(out) = convex(tris, &members) else {
                continue;
            };
            let k = parts.len() as u32;
            for (&t, &o) in members.iter().zip(&out) {
                let n = tris[t].compute_normal();
                of[t] = Some((k, if o { n } else { -n }));
            }
            let region = region(tris, &members, bounds, sun, sun_radius, reach);
            // Gathered a centimetre wider: a ray's single-precision origin is within a
            // millimetre of the point the region check reads.
            let pad = Vec3A::splat(0.01);
            let gather = Aabb::new(region.min - pad, region.max + pad);
            let near: Vec<Triangle> = tris
                .iter()
                .enumerate()
                .filter(|&(t, tri)| {
                    of[t].is_none_or(|(p, _)| p != k) && tri.aabb().intersect_aabb(&gather)
                })
                .map(|(_, tri)| *tri)
                .collect();
            // Neighbours are copies: all the parts' together hold at most one more mesh.
            if near.len() > copies {
                members.iter().for_each(|&t| of[t] = None);
                continue;
            }
            copies -= near.len();
            parts.push(Part {
                region,
                neighbours: Triangles::new(&near),
            });
        }
        ConvexParts { of, parts }
    }

    /// Whether triangle `source` lies on a part that a ray starting off it along `lift` and
    /// going along the unit `dir` leaves outward, its segment `a → b` (within the triangles'
    /// box) inside the part's region; then the part's neighbours, the only triangles that
    /// segment may meet.
    pub fn leaving(
        &self,
        source: usize,
        lift: &Vector3<f64>,
        dir: &Vector3<f64>,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
    ) -> Option<Option<&Triangles>> {
        let (part, outward) = (*self.of.get(source)?)?;
        // Started on the part's outer side, and going away from it.
        if outward.dot(v3a(lift)) <= 0.0 || outward.dot(v3a(dir)) <= 0.0 {
            return None;
        }
        let part = &self.parts[part as usize];
        let inside = |p| part.region.contains_point(v3a(p));
        (inside(a) && inside(b)).then_some(part.neighbours.as_ref())
    }

    /// How many convex parts were found.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.parts.len()
    }
}

/// A point or direction in the BVH's single precision.
pub(crate) fn v3a(v: &Vector3<f64>) -> Vec3A {
    Vec3A::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A point or direction of the BVH's in double precision.
pub(crate) fn v3d(v: Vec3A) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// The triangles that share vertices (the same position), as lists of triangle indices.
fn components(tris: &[Triangle]) -> Vec<Vec<usize>> {
    let mut ids: HashMap<[u32; 3], usize> = HashMap::new();
    let mut id = |v: Vec3A| {
        let n = ids.len();
        *ids.entry(v.to_array().map(f32::to_bits)).or_insert(n)
    };
    let vertices: Vec<[usize; 3]> = tris
        .iter()
        .map(|t| [t.v0, t.v1, t.v2].map(&mut id))
        .collect();
    let mut parent: Vec<usize> = (0..ids.len()).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for [a, b, c] in &vertices {
        for other in [b, c] {
            let (ra, ro) = (root(&mut parent, *a), root(&mut parent, *other));
            parent[ra] = ro;
        }
    }
    let mut groups: HashMap<usize, Vec<usize>> = HashMap::new();
    for (t, v) in vertices.iter().enumerate() {
        groups.entry(root(&mut parent, v[0])).or_default().push(t);
    }
    let mut groups: Vec<Vec<usize>> = groups.into_values().collect();
    groups.sort_by_key(|g| g[0]);
    groups
}

/// For a convex set of triangles, whether each one's normal points out of it (away from the
/// others' vertices); `None` where some vertex lies in front of some face, where all lie in
/// one plane, or where a triangle has no area.
fn convex(tris: &[Triangle], members: &[usize]) -> Option<Vec<bool>> {
    let mut vertices: Vec<Vector3<f64>> = members
        .iter()
        .flat_map(|&t| [tris[t].v0, tris[t].v1, tris[t].v2].map(v3d))
        .collect();
    vertices.sort_by_key(|v| [v.x, v.y, v.z].map(f64::to_bits));
    vertices.dedup();
    members
        .iter()
        .map(|&t| {
            let (a, b, c) = (v3d(tris[t].v0), v3d(tris[t].v1), v3d(tris[t].v2));
            let n = (b - a).cross(&(c - a)).try_normalize(0.0)?;
            let (mut front, mut behind) = (0.0f64, 0.0f64);
            for v in &vertices {
                let d = n.dot(&(v - a));
                front = front.max(d);
                behind = behind.max(-d);
                if front > SLACK_M && behind > SLACK_M {
                    return None;
                }
            }
            match (front > SLACK_M, behind > SLACK_M) {
                (false, true) => Some(true),
                (true, false) => Some(false),
                _ => None,
            }
        })
        .collect()
}

/// The box a ray leaving the part `members` stays in: the part's box grown by `reach` on
/// every side, and swept up toward the sun to the top of `bounds` (widened by the sun's
/// disk), where the sun is up.
fn region(
    tris: &[Triangle],
    members: &[usize],
    bounds: &Aabb,
    sun: &Vector3<f64>,
    sun_radius: f64,
    reach: f64,
) -> Aabb {
    let part = members
        .iter()
        .fold(Aabb::empty(), |b, &t| b.union(&tris[t].aabb()));
    let r = Vec3A::splat(reach as f32);
    let mut region = Aabb::new(part.min - r, part.max + r);
    if sun.y > 0.05 {
        let rise = (bounds.max.y - part.min.y).max(0.0) as f64;
        let t = rise / (sun.y - sun_radius).max(0.01);
        let shift = v3a(&(sun * t));
        let widen = Vec3A::splat((t * sun_radius * 1.5) as f32 + 0.01);
        region = region.union(&Aabb::new(
            part.min + shift - widen,
            part.max + shift + widen,
        ));
    }
    region
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    fn triangles(m: &Mesh) -> Vec<Triangle> {
        m.triangles
            .iter()
            .map(|t| Triangle {
                v0: t[0].into(),
                v1: t[1].into(),
                v2: t[2].into(),
            })
            .collect()
    }

    #[test]
    fn a_cone_is_a_convex_part_with_its_normals_out_and_a_dimpled_sheet_is_not() {
        let cone = triangles(&Mesh::mound([30.0, -20.0], 300.0, 60.0, [0.5; 3]));
        let parts = components(&cone);
        assert_eq!(parts.len(), 1);
        let out = convex(&cone, &parts[0]).expect("a cone is convex");
        // Outward: away from a point inside the cone, on its axis.
        let inside = Vec3A::new(30.0, 5.0, -20.0);
        for (t, o) in cone.iter().zip(&out) {
            let n = t.compute_normal();
            let away = n.dot((t.v0 + t.v1 + t.v2) / 3.0 - inside) > 0.0;
            assert_eq!(*o, away);
        }
        // A 12 × 12 sheet with a dimple in the middle: connected, but its faces have
        // vertices on both sides.
        let mut sheet = Mesh::default();
        let at = |i: usize, j: usize| {
            let (x, z) = (i as f32 - 6.0, j as f32 - 6.0);
            [x, -(-(x * x + z * z) / 4.0).exp(), z]
        };
        for i in 0..12 {
            for j in 0..12 {
                sheet.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)], 0);
                sheet.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)], 0);
            }
        }
        let sheet = triangles(&sheet);
        let parts = components(&sheet);
        assert_eq!((parts.len(), parts[0].len()), (1, 288));
        assert!(convex(&sheet, &parts[0]).is_none());
        // Two cones apart are two components.
        let mut two = Mesh::mound([0.0, 0.0], 100.0, 20.0, [0.5; 3]);
        two.append(Mesh::mound([500.0, 0.0], 100.0, 20.0, [0.5; 3]));
        assert_eq!(components(&triangles(&two)).len(), 2);
    }
}
