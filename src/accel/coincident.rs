//! The binary BVH build, kept O(n log n) for duplicated and coincident
//! primitives.
//!
//! obvhs builds by PLOC: primitives sorted by the Morton code of their box
//! centre, then passes that pair each node with the neighbour (within a
//! search window) whose union box has the least surface area and merge the
//! pairs that chose each other. When many neighbours cost the same, as N
//! copies of one triangle or N triangles about one centre do (one Morton
//! cell, equal union areas), every node's tie goes to the same side, only
//! one pair agrees per pass, and the build takes N passes of O(N):
//! O(N²), 17 s for 30k copies of a triangle.
//!
//! **Grouping**: primitives whose box centres fall in one cell of a grid of
//! 2²¹ cells per axis over the box of all centres (the resolution of
//! obvhs's 64-bit Morton codes), more than [`MAX_COINCIDENT`] of them, are
//! given to PLOC as one box (their union), and each such leaf is expanded
//! afterwards into a balanced subtree split by index (pbrt's fallback when
//! all centroids of a node coincide) with leaves of at most
//! `max_prims_per_leaf` primitives: depth ⌈log₂(N / leaf)⌉ + 1. A scene
//! without such groups, i.e. every ordinary scene (more than 16 triangle
//! centres within 2⁻²¹ of the scene's extent of each other is degenerate
//! data), is built exactly as before.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::time::Duration;

use obvhs::{aabb::Aabb, bvh2::node::Bvh2Node, bvh2::Bvh2, BvhBuildParams};

/// Groups of at most this many primitives in one cell are left to PLOC (a
/// run of k ties costs it at most k extra passes).
pub const MAX_COINCIDENT: usize = 16;

/// The binary BVH over `boxes` (obvhs' PLOC with `params`), with coincident
/// groups built as balanced subtrees (see the module documentation).
pub fn build_binary(boxes: &[Aabb], params: BvhBuildParams) -> Bvh2 {
    let groups = coincident_groups(boxes);
    if groups.is_empty() {
        return obvhs::bvh2::builder::build_bvh2(boxes, params, &mut Duration::default());
    }
    let mut grouped = vec![false; boxes.len()];
    for &i in groups.iter().flatten() {
        grouped[i as usize] = true;
    }
    let singles: Vec<u32> = (0..boxes.len() as u32).filter(|&i| !grouped[i as usize]).collect();
    let proxies: Vec<Aabb> =
        singles.iter().map(|&i| boxes[i as usize]).chain(groups.iter().map(|group| union(boxes, group))).collect();
    let mut bvh = obvhs::bvh2::builder::build_bvh2(&proxies, params, &mut Duration::default());
    let leaf_size = params.max_prims_per_leaf.max(1) as usize;
    let proxy_members = |p: u32| match groups.get((p as usize).wrapping_sub(singles.len())) {
        Some(group) => group.as_slice(),
        None => std::slice::from_ref(&singles[p as usize]),
    };
    let proxy_indices = std::mem::take(&mut bvh.primitive_indices);
    let mut indices = Vec::with_capacity(boxes.len());
    let mut members = Vec::new();
    for node_index in 0..bvh.nodes.len() {
        let node = bvh.nodes[node_index];
        if !node.is_leaf() {
            continue;
        }
        let range = node.first_index as usize..(node.first_index + node.prim_count) as usize;
        members.clear();
        members.extend(proxy_indices[range].iter().flat_map(|&p| proxy_members(p)));
        split_by_index(&mut bvh, node_index, &members, boxes, leaf_size, &mut indices);
    }
    bvh.primitive_indices = indices;
    // The maps obvhs keeps beside the tree no longer match it; the depth
    // grows by at most the subtrees' depth.
    bvh.parents.clear();
    bvh.primitives_to_nodes.clear();
    let largest = groups.iter().map(Vec::len).max().unwrap_or(0);
    bvh.max_depth += largest.div_ceil(leaf_size).next_power_of_two().trailing_zeros() as usize + 1;
    bvh
}

/// The groups of more than [`MAX_COINCIDENT`] primitives whose box centres
/// share a grid cell, each in increasing index order: a screening pass over
/// hashed counters (exact: no group is missed), then, only when it finds an
/// over-full counter, exact counts per cell and the groups.
fn coincident_groups(boxes: &[Aabb]) -> Vec<Vec<u32>> {
    const CELLS: f32 = (1u32 << 21) as f32;
    let mut bounds = Aabb::empty();
    for b in boxes {
        bounds.extend(b.center());
    }
    let extent = bounds.diagonal();
    let scale = glam::Vec3A::select(extent.cmpgt(glam::Vec3A::ZERO), CELLS / extent, glam::Vec3A::ZERO);
    let cell = |b: &Aabb| {
        // `as` saturates: NaN → 0, beyond the last cell → clamped.
        let q = ((b.center() - bounds.min) * scale).min(glam::Vec3A::splat(CELLS - 1.0));
        ((q.x as u64) << 42) | ((q.y as u64) << 21) | q.z as u64
    };
    // Exact screen: a cell's count is at most its counter's (cells may
    // share a counter, never split one), so no counter above the limit
    // means no group; a table of 4n counters makes a false alarm (which
    // only costs the exact pass below) vanishingly rare.
    let mask = (4 * boxes.len()).next_power_of_two() - 1;
    let mut screen = vec![0u8; mask + 1];
    let mut overfull = false;
    for b in boxes {
        let counter = &mut screen[mix(cell(b)) as usize & mask];
        *counter = counter.saturating_add(1);
        overfull |= *counter as usize > MAX_COINCIDENT;
    }
    if !overfull {
        return Vec::new();
    }
    let mut counts: HashMap<u64, u32, BuildHasherDefault<CellHasher>> =
        HashMap::with_capacity_and_hasher(boxes.len(), Default::default());
    for b in boxes {
        *counts.entry(cell(b)).or_insert(0) += 1;
    }
    // Group index per over-full cell, in order of first appearance.
    let mut group_of: HashMap<u64, usize, BuildHasherDefault<CellHasher>> = HashMap::default();
    let mut groups: Vec<Vec<u32>> = Vec::new();
    for (i, b) in boxes.iter().enumerate() {
        let key = cell(b);
        if counts[&key] as usize > MAX_COINCIDENT {
            let g = *group_of.entry(key).or_insert_with(|| {
                groups.push(Vec::new());
                groups.len() - 1
            });
            groups[g].push(i as u32);
        }
    }
    groups
}

/// Both halves of a 64×64→128-bit product: every key bit reaches the low
/// bits (a table index) and the high bits.
fn mix(key: u64) -> u64 {
    let product = key as u128 * 0x9E37_79B9_7F4A_7C15;
    product as u64 ^ (product >> 64) as u64
}

/// Hashes a cell key by [`mix`] (the keys are grid cells, not secrets:
/// SipHash's strength buys nothing here).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, key: u64) {
        self.0 = mix(self.0 ^ key);
    }
}

fn union(boxes: &[Aabb], members: &[u32]) -> Aabb {
    members.iter().fold(Aabb::empty(), |acc, &i| acc.union(&boxes[i as usize]))
}

/// Makes node `node_index` the root of a balanced tree over `members`
/// (halves by position, leaves of at most `leaf_size`), appending its
/// primitives to `indices` and its inner nodes' children to `bvh.nodes`.
fn split_by_index(
    bvh: &mut Bvh2,
    node_index: usize,
    members: &[u32],
    boxes: &[Aabb],
    leaf_size: usize,
    indices: &mut Vec<u32>,
) {
    let aabb = union(boxes, members);
    if members.len() <= leaf_size {
        bvh.nodes[node_index] = Bvh2Node::new(aabb, members.len() as u32, indices.len() as u32);
        indices.extend_from_slice(members);
        return;
    }
    let first_child = bvh.nodes.len();
    bvh.nodes[node_index] = Bvh2Node::new(aabb, 0, first_child as u32);
    bvh.nodes.extend([Bvh2Node::default(); 2]);
    let (left, right) = members.split_at(members.len() / 2);
    split_by_index(bvh, first_child, left, boxes, leaf_size, indices);
    split_by_index(bvh, first_child + 1, right, boxes, leaf_size, indices);
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3A;

    fn depth_and_largest_leaf(bvh: &Bvh2, node: usize) -> (usize, u32) {
        let n = &bvh.nodes[node];
        if n.is_leaf() {
            return (1, n.prim_count);
        }
        let (a, la) = depth_and_largest_leaf(bvh, n.first_index as usize);
        let (b, lb) = depth_and_largest_leaf(bvh, n.first_index as usize + 1);
        (1 + a.max(b), la.max(lb))
    }

    /// Every primitive is in exactly one leaf, and every node's box holds
    /// its children's boxes (or its primitives' boxes).
    fn assert_valid(bvh: &Bvh2, boxes: &[Aabb]) {
        let mut seen = vec![0u32; boxes.len()];
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = &bvh.nodes[i];
            let contains = |b: &Aabb| n.aabb().min.cmple(b.min).all() && n.aabb().max.cmpge(b.max).all();
            if n.is_leaf() {
                for &p in &bvh.primitive_indices[n.first_index as usize..(n.first_index + n.prim_count) as usize] {
                    seen[p as usize] += 1;
                    assert!(contains(&boxes[p as usize]), "leaf {i} misses primitive {p}");
                }
            } else {
                for c in [n.first_index as usize, n.first_index as usize + 1] {
                    assert!(contains(bvh.nodes[c].aabb()), "node {i} misses child {c}");
                    stack.push(c);
                }
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "primitives not in exactly one leaf");
    }

    /// 20000 copies of one box plus 300 copies of another and 50 distinct
    /// boxes: a valid tree of depth O(log n) (at most 2·log₂ n) with leaves
    /// of at most 8; before grouping, PLOC made a chain of depth ≈ n.
    #[test]
    fn duplicates_build_a_balanced_tree() {
        let mut boxes = vec![Aabb::new(Vec3A::ZERO, Vec3A::new(1.0, 1.0, 0.01)); 20_000];
        boxes.extend(vec![Aabb::new(Vec3A::splat(5.0), Vec3A::splat(6.0)); 300]);
        boxes.extend((0..50).map(|i| Aabb::new(Vec3A::splat(i as f32 * 0.3), Vec3A::splat(i as f32 * 0.3 + 0.1))));
        let bvh = build_binary(&boxes, BvhBuildParams::medium_build());
        assert_valid(&bvh, &boxes);
        let (depth, largest) = depth_and_largest_leaf(&bvh, 0);
        let bound = 2.0 * (boxes.len() as f64).log2();
        assert!((depth as f64) <= bound, "depth {depth} > {bound}");
        assert!(largest <= 8, "a leaf of {largest} primitives");
        assert!(bvh.max_depth >= depth);
    }

    /// Concentric boxes of increasing size (one centre, every union the
    /// larger box: PLOC's other quadratic case) are grouped too.
    #[test]
    fn concentric_boxes_build_a_balanced_tree() {
        let boxes: Vec<Aabb> =
            (0..5000).map(|i| Aabb::new(Vec3A::splat(-1.0 - i as f32), Vec3A::splat(1.0 + i as f32))).collect();
        let bvh = build_binary(&boxes, BvhBuildParams::medium_build());
        assert_valid(&bvh, &boxes);
        let (depth, _) = depth_and_largest_leaf(&bvh, 0);
        assert!(depth <= 12, "depth {depth}");
    }

    /// Without groups the build is obvhs' own, node for node.
    #[test]
    fn ordinary_boxes_build_as_obvhs_does() {
        let boxes: Vec<Aabb> = (0..2000)
            .map(|i| {
                let c = Vec3A::new((i % 13) as f32, (i % 17) as f32 * 0.7, (i / 221) as f32 * 1.3);
                Aabb::new(c, c + Vec3A::splat(0.5))
            })
            .collect();
        assert!(coincident_groups(&boxes).is_empty());
        let ours = build_binary(&boxes, BvhBuildParams::medium_build());
        let theirs = obvhs::bvh2::builder::build_bvh2(&boxes, BvhBuildParams::medium_build(), &mut Duration::default());
        assert_eq!(ours.primitive_indices, theirs.primitive_indices);
        assert_eq!(ours.nodes.len(), theirs.nodes.len());
        for (a, b) in ours.nodes.iter().zip(&theirs.nodes) {
            assert_eq!((a.aabb(), a.prim_count, a.first_index), (b.aabb(), b.prim_count, b.first_index));
        }
    }
}
