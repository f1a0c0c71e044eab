//! A wide BVH collapsed from obvhs' binary SAH BVH, traversed with one ray
//! against all children of a node at once: 8 children in AVX lanes when the
//! build targets AVX (the default x86-64-v3, see .cargo/config.toml), else 4
//! in SSE lanes (scalar off x86-64).
//!
//! **Collapse** (as Embree's BVH4/BVH8 and pbrt's wide BVHs do): a node
//! takes a binary node's two children and, while it has fewer than WIDTH,
//! replaces the inner child of largest surface area by its two children.
//! Leaves keep obvhs' primitive ranges, so the BVH-ordered triangle arrays
//! are shared.
//!
//! **Slab test**: for a ray o + t·d and a box [lo, hi], along each axis the
//! entry and exit are t = (plane − o)·(1/d), with the near plane lo when
//! 1/d ≥ 0 and hi otherwise; the box is hit when
//! max(t_near,x, t_near,y, t_near,z, 0) ≤ min(t_far,x, t_far,y, t_far,z, t_max).
//! 1/d is exact (correctly rounded) except that |d| < 1/f32::MAX gives
//! ±f32::MAX: nothing is NaN (0·f32::MAX = 0, ±∞·f32::MAX = ±∞), and unlike a
//! clamp at 1/ε no slab interval is ever shortened. Empty child slots hold
//! the inverted box [+∞, −∞], which every ray misses. The boxes are padded
//! at build by more than the rounding error of this test (see `Accel::build`).

use std::mem::MaybeUninit;

use glam::Vec3;
use obvhs::bvh2::Bvh2;
use obvhs::faststack::FastStack;

/// Children per node: one per SIMD lane of the slab test.
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
pub const WIDTH: usize = 8;
/// Children per node: one per SIMD lane of the slab test.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
pub const WIDTH: usize = 4;

/// A node: the boxes of up to WIDTH children, structure of arrays.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    /// bounds[axis + 3·is_max][slot].
    bounds: [[f32; WIDTH]; 6],
    /// Inner child: its node index; leaf: its first primitive.
    child: [u32; WIDTH],
    /// 0 for an inner child (or an empty slot), else the leaf's primitive count.
    count: [u32; WIDTH],
}

impl Node {
    /// Bit mask of the slots that hold a leaf.
    #[inline(always)]
    fn leaf_mask(&self) -> u32 {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        // SAFETY: AVX2 is enabled at compile time; `count` is 32-byte aligned (64-byte node, 192-byte offset).
        unsafe {
            use std::arch::x86_64::*;
            let count = _mm256_load_si256(self.count.as_ptr().cast());
            let inner = _mm256_cmpeq_epi32(count, _mm256_setzero_si256());
            !(_mm256_movemask_ps(_mm256_castsi256_ps(inner)) as u32) & ((1 << WIDTH) - 1)
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            (0..WIDTH).filter(|&slot| self.count[slot] > 0).fold(0, |mask, slot| mask | 1 << slot)
        }
    }

    const EMPTY: Self = Self {
        bounds: [
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
        ],
        child: [u32::MAX; WIDTH],
        count: [0; WIDTH],
    };
}

/// The wide BVH.
#[derive(Clone, Debug)]
pub struct WideBvh {
    nodes: Vec<Node>,
    /// Depth of the deepest node (root = 1): bounds the traversal stack at
    /// WIDTH − 1 entries per level.
    depth: usize,
}

/// A ray prepared for slab tests.
#[derive(Clone, Copy, Debug)]
pub struct SlabRay {
    origin: Vec3,
    inverse_direction: Vec3,
    /// Index into `Node::bounds` of the near plane per axis.
    near: [usize; 3],
    /// Index into `Node::bounds` of the far plane per axis.
    far: [usize; 3],
}

impl SlabRay {
    /// The ray o + t·d.
    #[inline]
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        let inverse = |d: f32| if d.abs() < 1.0 / f32::MAX { f32::MAX.copysign(d) } else { 1.0 / d };
        let inverse_direction = Vec3::new(inverse(direction.x), inverse(direction.y), inverse(direction.z));
        let near = [0, 1, 2].map(|axis| if inverse_direction[axis] < 0.0 { axis + 3 } else { axis });
        let far = near.map(|plane| (plane + 3) % 6);
        Self { origin, inverse_direction, near, far }
    }
}

/// A traversal stack of N entries, inline and not initialised (zeroing a
/// stack per ray showed up as a memset in the profile). Pushing more than N
/// entries panics; `WideBvh::stack_size` says which N suffices.
pub struct InlineStack<const N: usize> {
    entries: [MaybeUninit<u64>; N],
    len: usize,
}

impl<const N: usize> InlineStack<N> {
    /// An empty stack.
    #[inline(always)]
    pub fn new() -> Self {
        Self { entries: [MaybeUninit::uninit(); N], len: 0 }
    }
}

impl<const N: usize> FastStack<u64> for InlineStack<N> {
    #[inline(always)]
    fn push(&mut self, v: u64) {
        self.entries[self.len] = MaybeUninit::new(v);
        self.len += 1;
    }

    #[inline(always)]
    fn pop_fast(&mut self) -> u64 {
        self.pop().unwrap_or_default()
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<u64> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: entries below len were written by push.
        Some(unsafe { self.entries[self.len].assume_init() })
    }

    fn len(&self) -> usize {
        self.len
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn clear(&mut self) {
        self.len = 0;
    }
}

/// A binary node's box and children, read from obvhs.
struct BinaryNode {
    half_area: f32,
    lo: Vec3,
    hi: Vec3,
    leaf: bool,
    first: u32,
    count: u32,
}

fn binary_node(bvh: &Bvh2, index: u32) -> BinaryNode {
    let node = &bvh.nodes[index as usize];
    let aabb = node.aabb();
    BinaryNode {
        half_area: aabb.half_area(),
        lo: Vec3::from(aabb.min),
        hi: Vec3::from(aabb.max),
        leaf: node.is_leaf(),
        first: node.first_index,
        count: node.prim_count,
    }
}

impl WideBvh {
    /// Collapses a binary BVH (non-empty).
    pub fn from_binary(bvh: &Bvh2) -> Self {
        let mut wide = Self { nodes: Vec::with_capacity(bvh.nodes.len() / 2 + 1), depth: 0 };
        if bvh.nodes.is_empty() {
            wide.nodes.push(Node::EMPTY);
            return wide;
        }
        let root = binary_node(bvh, 0);
        if root.leaf {
            let mut node = Node::EMPTY;
            set_slot(&mut node, 0, &root, root.first);
            wide.nodes.push(node);
            wide.depth = 1;
        } else {
            wide.collapse(bvh, 0, 1);
        }
        wide
    }

    /// Builds the node for binary inner node `index` and its subtree;
    /// returns its index.
    fn collapse(&mut self, bvh: &Bvh2, index: u32, depth: usize) -> u32 {
        self.depth = self.depth.max(depth);
        let first = bvh.nodes[index as usize].first_index;
        let mut children = vec![first, first + 1];
        while children.len() < WIDTH {
            let widest = children
                .iter()
                .enumerate()
                .filter(|(_, &c)| !binary_node(bvh, c).leaf)
                .max_by(|a, b| binary_node(bvh, *a.1).half_area.total_cmp(&binary_node(bvh, *b.1).half_area));
            let Some((slot, &c)) = widest else { break };
            let grandchild = bvh.nodes[c as usize].first_index;
            children[slot] = grandchild;
            children.push(grandchild + 1);
        }
        let node_index = self.nodes.len() as u32;
        self.nodes.push(Node::EMPTY);
        let mut node = Node::EMPTY;
        for (slot, &c) in children.iter().enumerate() {
            let child = binary_node(bvh, c);
            let target = if child.leaf { child.first } else { self.collapse(bvh, c, depth + 1) };
            set_slot(&mut node, slot, &child, target);
        }
        self.nodes[node_index as usize] = node;
        node_index
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// Depth of the deepest node (root = 1).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Most primitives in one leaf.
    pub fn largest_leaf(&self) -> usize {
        self.nodes.iter().flat_map(|n| n.count).max().unwrap_or(0) as usize
    }

    /// Entries the traversal stack may need.
    pub fn stack_size(&self) -> usize {
        (WIDTH - 1) * self.depth + 1
    }

    /// Closest-hit traversal: `leaf(first, count, t_max)` tests a leaf's
    /// primitives and returns the new t_max when it found a closer hit.
    /// At each node the hit leaves are tested first, near to far (ties by
    /// slot), while their entry distance is within t_max; then the nearest
    /// inner child within t_max is entered and the others are stacked far
    /// to near (a node with one hit child of a kind skips the sort). This
    /// is the order of a single near-to-far pass over all hit children,
    /// since a node's leaves were always tested before its inner children
    /// were entered. A stacked node is skipped when its entry distance
    /// exceeds the current t_max. Returns the final t_max.
    #[inline]
    pub fn closest<S: FastStack<u64>>(
        &self,
        stack: &mut S,
        ray: &SlabRay,
        mut t_max: f32,
        mut leaf: impl FnMut(u32, u32, f32) -> Option<f32>,
    ) -> f32 {
        let mut node_index = 0u32;
        loop {
            let node = &self.nodes[node_index as usize];
            let (mask, t_near) = slab_test(node, ray, t_max);
            let leaves = mask & node.leaf_mask();
            let inner = mask & !leaves;
            // The hit leaves near to far (ties by slot), each only while its
            // entry distance is within t_max, which they shrink.
            if leaves & (leaves.wrapping_sub(1)) == 0 {
                if leaves != 0 {
                    let slot = leaves.trailing_zeros() as usize;
                    if let Some(t) = leaf(node.child[slot], node.count[slot], t_max) {
                        t_max = t;
                    }
                }
            } else {
                let (order, hits) = sorted(leaves, &t_near);
                for &key in &order[..hits] {
                    let (slot, t) = unpack(key);
                    if t > t_max {
                        break;
                    }
                    if let Some(t) = leaf(node.child[slot as usize], node.count[slot as usize], t_max) {
                        t_max = t;
                    }
                }
            }
            // Then the nearest inner child within t_max, the others stacked
            // far to near.
            if inner & (inner.wrapping_sub(1)) == 0 {
                if inner != 0 {
                    let slot = inner.trailing_zeros() as usize;
                    if t_near[slot] <= t_max {
                        node_index = node.child[slot];
                        continue;
                    }
                }
            } else {
                let (order, hits) = sorted(inner, &t_near);
                let within = order[..hits].iter().take_while(|&&key| unpack(key).1 <= t_max).count();
                if within > 0 {
                    for &key in order[1..within].iter().rev() {
                        let (slot, t) = unpack(key);
                        stack.push(pack(node.child[slot as usize], t));
                    }
                    node_index = node.child[unpack(order[0]).0 as usize];
                    continue;
                }
            }
            loop {
                let Some(entry) = stack.pop() else { return t_max };
                let (child, t) = unpack(entry);
                if t <= t_max {
                    node_index = child;
                    break;
                }
            }
        }
    }

    /// Any-hit traversal: true as soon as `leaf(first, count, t_max)` is.
    #[inline]
    pub fn any<S: FastStack<u64>>(
        &self,
        stack: &mut S,
        ray: &SlabRay,
        t_max: f32,
        mut leaf: impl FnMut(u32, u32, f32) -> bool,
    ) -> bool {
        let mut node_index = 0u32;
        loop {
            let node = &self.nodes[node_index as usize];
            let (mut mask, _) = slab_test(node, ray, t_max);
            let mut next = None;
            while mask != 0 {
                let slot = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if node.count[slot] > 0 {
                    if leaf(node.child[slot], node.count[slot], t_max) {
                        return true;
                    }
                } else if let Some(previous) = next.replace(node.child[slot]) {
                    stack.push(previous as u64);
                }
            }
            match next {
                Some(child) => node_index = child,
                None => match stack.pop() {
                    Some(entry) => node_index = entry as u32,
                    None => return false,
                },
            }
        }
    }
}

fn set_slot(node: &mut Node, slot: usize, child: &BinaryNode, target: u32) {
    for axis in 0..3 {
        node.bounds[axis][slot] = child.lo[axis];
        node.bounds[axis + 3][slot] = child.hi[axis];
    }
    node.child[slot] = target;
    node.count[slot] = if child.leaf { child.count } else { 0 };
}

/// A stack entry or sort key: t's bits above a node (or slot) index. For
/// t ≥ +0, as every entry distance is (the slab test clamps it at +0), the
/// keys order as (t, index). Any order finds the closest t; near to far
/// is the fast one.
#[inline]
fn pack(node: u32, t: f32) -> u64 {
    ((t.to_bits() as u64) << 32) | node as u64
}

#[inline]
fn unpack(entry: u64) -> (u32, f32) {
    (entry as u32, f32::from_bits((entry >> 32) as u32))
}

/// The slots of `mask` as keys pack(slot, t_near) in increasing order
/// (by entry distance, ties by slot): insertion sort of ≤ WIDTH keys, one
/// integer compare each (t_near ≥ +0, see `pack`). Returns the keys and
/// how many there are.
#[inline(always)]
fn sorted(mut mask: u32, t_near: &[f32; WIDTH]) -> ([u64; WIDTH], usize) {
    let mut order = [0u64; WIDTH];
    let mut hits = 0;
    while mask != 0 {
        let slot = mask.trailing_zeros();
        mask &= mask - 1;
        let key = pack(slot, t_near[slot as usize]);
        let mut j = hits;
        while j > 0 && order[j - 1] > key {
            order[j] = order[j - 1];
            j -= 1;
        }
        order[j] = key;
        hits += 1;
    }
    (order, hits)
}

/// The WIDTH slab tests: (bit mask of the hit slots, entry distances).
#[inline(always)]
fn slab_test(node: &Node, ray: &SlabRay, t_max: f32) -> (u32, [f32; WIDTH]) {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    // SAFETY: AVX is enabled at compile time; Node is 64-byte aligned, so every row is 32-byte aligned.
    unsafe {
        use std::arch::x86_64::*;
        let axis_t = |axis: usize, plane: usize| {
            let bounds = _mm256_load_ps(node.bounds[plane].as_ptr());
            _mm256_mul_ps(
                _mm256_sub_ps(bounds, _mm256_set1_ps(ray.origin[axis])),
                _mm256_set1_ps(ray.inverse_direction[axis]),
            )
        };
        let t_near = _mm256_max_ps(
            _mm256_max_ps(axis_t(0, ray.near[0]), axis_t(1, ray.near[1])),
            _mm256_max_ps(axis_t(2, ray.near[2]), _mm256_setzero_ps()),
        );
        let t_far = _mm256_min_ps(
            _mm256_min_ps(axis_t(0, ray.far[0]), axis_t(1, ray.far[1])),
            _mm256_min_ps(axis_t(2, ray.far[2]), _mm256_set1_ps(t_max)),
        );
        let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t_near, t_far)) as u32;
        let mut near = [0.0f32; WIDTH];
        _mm256_storeu_ps(near.as_mut_ptr(), t_near);
        (mask, near)
    }
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx")))]
    // SAFETY: SSE is part of x86_64; Node is 64-byte aligned, so every row is 16-byte aligned.
    unsafe {
        use std::arch::x86_64::*;
        let axis_t = |axis: usize, plane: usize| {
            let bounds = _mm_load_ps(node.bounds[plane].as_ptr());
            _mm_mul_ps(_mm_sub_ps(bounds, _mm_set1_ps(ray.origin[axis])), _mm_set1_ps(ray.inverse_direction[axis]))
        };
        let t_near = _mm_max_ps(
            _mm_max_ps(axis_t(0, ray.near[0]), axis_t(1, ray.near[1])),
            _mm_max_ps(axis_t(2, ray.near[2]), _mm_setzero_ps()),
        );
        let t_far = _mm_min_ps(
            _mm_min_ps(axis_t(0, ray.far[0]), axis_t(1, ray.far[1])),
            _mm_min_ps(axis_t(2, ray.far[2]), _mm_set1_ps(t_max)),
        );
        let mask = _mm_movemask_ps(_mm_cmple_ps(t_near, t_far)) as u32;
        let mut near = [0.0f32; WIDTH];
        _mm_storeu_ps(near.as_mut_ptr(), t_near);
        (mask, near)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut mask = 0;
        let mut near = [0.0f32; WIDTH];
        for slot in 0..WIDTH {
            let t =
                |axis: usize, plane: usize| (node.bounds[plane][slot] - ray.origin[axis]) * ray.inverse_direction[axis];
            let t0 = t(0, ray.near[0]).max(t(1, ray.near[1])).max(t(2, ray.near[2])).max(0.0);
            let t1 = t(0, ray.far[0]).min(t(1, ray.far[1])).min(t(2, ray.far[2])).min(t_max);
            if t0 <= t1 {
                mask |= 1 << slot;
            }
            // f32::max may return −0 for max(−0, 0); the sort keys need +0.
            near[slot] = if t0 == 0.0 { 0.0 } else { t0 };
        }
        (mask, near)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obvhs::aabb::Aabb;
    use obvhs::faststack::HeapStack;
    use obvhs::BvhBuildParams;
    use std::time::Duration;

    fn boxes(seed: u32, n: usize) -> Vec<Aabb> {
        let mut rng = crate::sampling::Pcg32::new(seed as u64, 1);
        (0..n)
            .map(|_| {
                let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0;
                let h = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 0.5;
                Aabb::new((c - h).into(), (c + h).into())
            })
            .collect()
    }

    fn build(prims: &[Aabb]) -> (Bvh2, WideBvh) {
        let binary = obvhs::bvh2::builder::build_bvh2(prims, BvhBuildParams::medium_build(), &mut Duration::default());
        let wide = WideBvh::from_binary(&binary);
        (binary, wide)
    }

    fn ray_box(lo: Vec3, hi: Vec3, ray: &SlabRay, t_max: f32) -> Option<f32> {
        let t0 = (lo - ray.origin) * ray.inverse_direction;
        let t1 = (hi - ray.origin) * ray.inverse_direction;
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element().min(t_max);
        (near <= far).then_some(near)
    }

    /// Closest and any-hit traversal over boxes-as-primitives find exactly
    /// what testing every box finds, for 2000 random rays (including
    /// axis-parallel ones) over 1, 5 and 300 boxes.
    #[test]
    fn traversal_matches_brute_force() {
        for (seed, n) in [(1u32, 1usize), (2, 5), (3, 300)] {
            let prims = boxes(seed, n);
            let (bvh, wide) = build(&prims);
            let ordered: Vec<Aabb> = bvh.primitive_indices.iter().map(|&i| prims[i as usize]).collect();
            let mut rng = crate::sampling::Pcg32::new(seed as u64, 2);
            for r in 0..2000 {
                let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 14.0 - 2.0;
                let mut d = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
                if r % 4 == 0 {
                    d = Vec3::ZERO.with_x(1.0 - 2.0 * (r % 8 == 0) as u32 as f32);
                }
                let ray = SlabRay::new(o, d);
                let t_max = if r % 3 == 0 { 5.0 } else { f32::INFINITY };
                let hit = |i: u32| {
                    ray_box(Vec3::from(ordered[i as usize].min), Vec3::from(ordered[i as usize].max), &ray, t_max)
                };
                let expected = (0..n as u32).filter_map(hit).fold(f32::INFINITY, f32::min);
                let mut stack = HeapStack::<u64>::new_with_capacity(wide.stack_size());
                let found = wide.closest(&mut stack, &ray, t_max, |first, count, t| {
                    (first..first + count).filter_map(hit).filter(|&h| h < t).reduce(f32::min)
                });
                let expected_t = if expected.is_finite() { expected } else { t_max };
                assert_eq!(found, expected_t, "ray {r} over {n} boxes");
                let mut stack = HeapStack::<u64>::new_with_capacity(wide.stack_size());
                let any = wide
                    .any(&mut stack, &ray, t_max, |first, count, _| (first..first + count).any(|i| hit(i).is_some()));
                assert_eq!(any, expected.is_finite(), "ray {r}");
            }
        }
    }

    /// Each node's leaf mask marks exactly the slots holding a leaf (count
    /// > 0), never an inner child or an empty slot.
    #[test]
    fn leaf_mask_marks_the_leaves() {
        let (_, wide) = build(&boxes(4, 500));
        assert!(wide.nodes.len() > 10);
        for node in &wide.nodes {
            let expected = (0..WIDTH).filter(|&slot| node.count[slot] > 0).fold(0u32, |m, slot| m | 1 << slot);
            assert_eq!(node.leaf_mask(), expected);
        }
        assert_eq!(Node::EMPTY.leaf_mask(), 0);
    }

    /// No NaN from zero direction components: a ray along +x from a point on
    /// a box's face plane (0·∞ would be NaN) hits the box; a ray along +x
    /// beside the box misses it.
    #[test]
    fn zero_direction_components_are_exact() {
        let prims = vec![Aabb::new(Vec3::new(1.0, 0.0, 0.0).into(), Vec3::new(2.0, 1.0, 1.0).into())];
        let (_, wide) = build(&prims);
        let mut stack = HeapStack::<u64>::new_with_capacity(wide.stack_size());
        let on_face = SlabRay::new(Vec3::new(0.0, 0.0, 0.5), Vec3::X);
        assert!(wide.any(&mut stack, &on_face, f32::INFINITY, |_, _, _| true));
        let beside = SlabRay::new(Vec3::new(0.0, 1.0 + 1e-6, 0.5), Vec3::X);
        assert!(!wide.any(&mut stack, &beside, f32::INFINITY, |_, _, _| true));
        // A tiny non-zero component keeps its exact inverse: the ray from
        // 1e-3 below the top face with d_y = 1e-9 leaves the slab at
        // t = 1e6, so a box at x ∈ [1e5, 1e5 + 1] is still hit (1/ε
        // clamping would cut the slab at t ≈ 8.4e3).
        let prims = vec![Aabb::new(Vec3::new(1e5, 0.0, 0.0).into(), Vec3::new(1e5 + 1.0, 1.0, 1.0).into())];
        let (_, wide) = build(&prims);
        let grazing = SlabRay::new(Vec3::new(0.0, 1.0 - 1e-3, 0.5), Vec3::new(1.0, 1e-9, 0.0));
        assert!(wide.any(&mut stack, &grazing, f32::INFINITY, |_, _, _| true));
    }
}
