//! Path reuse across neighbouring pixels (Bekaert, Sbert and Halton 2002,
//! "Accelerating path tracing by re-using paths"): the `path` integrator's
//! `reuse` parameter (an extension; Mitsuba has no such option).
//!
//! **The split.** Pixels are grouped in square blocks of B×B fixed in the
//! sensor image (corners at multiples of B), each pixel of a block taking
//! its sample of the same index.
//! Pixel p's camera path hits its first vertex x_p, samples x_p's BSDF
//! (density p_p(ω), solid angle) and hits the second vertex y_p. Its
//! radiance splits at x_p into
//!
//! - the *own* part: emission at x_p, next-event estimation (NEE) at x_p,
//!   and the emission of y_p toward x_p with its MIS weight, exactly as the
//!   path tracer computes them (`head`, from p's path only), and
//! - the *indirect* part I_p = ∫_A f_p(ω_o,p, ω(y)) G(x_p, y) V(x_p, y)
//!   L_r(y → x_p) dA(y), with f_p the BSDF at x_p times its cosine (as
//!   penumbra's BSDFs evaluate it), G(x, y) = |cos θ_y| / ‖y − x‖² (the
//!   solid angle per area at y, θ_y against y's geometric normal), and
//!   L_r(y → x) the radiance *reflected* at y toward x (NEE at y and
//!   everything the path from y on gathers; not y's emission).
//!
//! **The estimator** of I_p uses every block pixel's y_q as a sample from
//! its own technique, pixel q's BSDF sampling at x_q, whose density in area
//! measure is p̃_q(y) = p_q(ω(x_q → y))·G(x_q, y)·V(x_q, y). With the
//! balance heuristic (multi-sample MIS, one sample per technique):
//!
//! Î_p = Σ_q c_q(y_q) · f_p(ω(x_p → y_q)) G(x_p, y_q) V(x_p, y_q) L̂_r(y_q) / D(y_q),
//! D(y) = Σ_k c_k(y) p̃_k(y),
//!
//! with L̂_r(y_q) the reflected radiance pixel q's path estimated beyond
//! y_q, and c_k(y) ∈ {0, 1} which techniques may be combined at y:
//!
//! - at a `diffuse` y (Lambert: L_r(y → x) is the same for every x on one
//!   side of y's shading normal, and so is the estimator from y on, whose
//!   sampling, NEE and MIS weights at y do not depend on the direction to
//!   x), c_k(y) = 1 when x_k is on the side of y that x_q is on (for a
//!   two-sided or one-sided material the other side's L_r is another
//!   quantity), 0 otherwise;
//! - at any other y (Phong: L_r depends on the direction to x),
//!   c_k(y) = [k = q]: y_q serves only its own pixel, which gets the path
//!   tracer's estimate β_q·L̂_r(y_q), β_q = f_q/p_q its BSDF weight.
//!
//! For the own sample (q = p) the term is β_p·L̂_r(y_p)·p̃_p(y_p)/D(y_p)
//! (the factor V·f·G/p̃ is the BSDF weight the path used).
//!
//! **Why it is unbiased.** Given the first vertices {x_k} (the camera rays),
//! y_q is distributed with density p̃_q, and L̂_r(y_q) is an unbiased
//! estimate of L_r(y_q → x_q) = L_r(y_q → x_p) wherever c_p(y_q) = 1. Term q
//! of Î_p then has the expectation ∫ w_q(y) g_p(y) dA with g_p the
//! integrand of I_p and w_q = c_q p̃_q / D; the weights of all techniques
//! sum to 1 wherever g_p ≠ 0 (D includes p itself, whose density is
//! positive wherever f_p is: Lambert's and Phong's sampling cover their
//! lobes), so Σ_q E[term q] = I_p (Veach's multi-sample MIS). The
//! visibility V(x_k, y_q) is in the densities: a technique cannot produce a
//! point it does not see, and leaving V out of D would bias the estimate
//! low. So each block of N pixels traces up to N(N − 1) shadow rays per
//! sample index, one from each x_k to each other pixel's y_q, skipped where
//! c_k(y_q) = 0, where x_k's BSDF is 0 and has density 0 toward y_q, or
//! where L̂_r(y_q) = 0 (its terms vanish). D is the same for every pixel
//! using y_q, so it is summed once.
//!
//! **Edge cases.** A pixel whose camera ray escapes (or whose path ends
//! before sampling x's BSDF: `max_depth` ≤ 1) has no technique; one whose
//! BSDF sample at x fails or escapes has a technique (D counts its density)
//! but no sample (the environment it may see is its direct light, in its
//! own part). Russian roulette is not played right after x (x's sample
//! must reach y; only `rr_depth` = 1 notices), and from y on it decides on
//! the whole path's throughput as without reuse, with depth counted as on
//! the own path (`max_depth`, `rr_depth`, `hide_emitters`, `ambient` mean
//! what they mean without reuse). Reuse runs where the render runs the
//! path tracer in a Lambert/Phong kernel ([`crate::scene::Kernel`]:
//! constant `diffuse`/`phong` materials, a box filter, no AOVs) and
//! `max_depth` ≥ 3 (shorter paths have no indirect light); elsewhere the
//! path tracer renders without it. With B = 1 each pixel's estimate is the
//! path tracer's (the same random numbers; the sum is split in two, so
//! equal to rounding).
//!
//! Determinism: every pixel sample draws from the sampler positioned on
//! (pixel, index) as without reuse, and a block is fixed in the image, so
//! images depend neither on the thread count nor on the tiles or a
//! `--crop`: a tile traces the partners of its pixels that lie outside it
//! (at tile edges a block does not fit, B ∤ 16, and at crop edges), and a
//! crop's pixels are those of the whole render bit for bit. Pixels of a block are correlated; the
//! per-pixel variance (`--aov variance`) is still that pixel's.

use glam::{UVec2, Vec2, Vec3};

use crate::bsdf::{Bsdf, Material};
use crate::geometry::SurfaceInteraction;
use crate::math::{Frame, Ray, Rgb};
use crate::sampling::Sampler;
use crate::scene::{Kernel, KernelChoice, Scene};

use super::path::PathSplit;
use super::{Integrator, PathIntegrator};

/// The block edge without `reuse` in the scene (measured: the block that
/// wins on the Cornell box, the bunny and veach-mis with both samplers,
/// compare/results/path-reuse.md).
pub const DEFAULT_BLOCK: u32 = 2;

/// The largest block edge `reuse` accepts.
pub const MAX_BLOCK: u32 = 8;

/// Path reuse in blocks of `block`×`block` pixels, for one render.
#[derive(Clone, Copy, Debug)]
pub struct PathReuse<'a> {
    tracer: &'a PathIntegrator,
    block: u32,
}

impl Integrator {
    /// The path reuse this integrator asks for in kernel `K`, if it applies
    /// (see the module documentation; `None` renders without it).
    pub fn path_reuse<K: Kernel>(&self) -> Option<PathReuse<'_>> {
        match self {
            Integrator::Path(tracer) if K::LAMBERT_PHONG && tracer.reuse > 1 && tracer.max_depth >= 3 => {
                Some(PathReuse { tracer, block: tracer.reuse })
            }
            _ => None,
        }
    }
}

/// The warning for a `reuse` the scene asked for and its materials rule
/// out (reuse runs in the Lambert/Phong kernels only): the render goes on
/// without it. The default block is silent where it cannot apply.
pub(super) fn reuse_warnings(tracer: &PathIntegrator, scene: &Scene) -> Vec<String> {
    match tracer.reuse_asked && tracer.reuse > 1 && scene.kernel_choice() == KernelChoice::General {
        true => vec![format!(
            "path: 'reuse' = {} needs constant 'diffuse' and 'phong' materials only (no textures, mixes, normal or \
             bump maps); rendering without path reuse",
            tracer.reuse
        )],
        false => Vec::new(),
    }
}

/// A tile of the film: (x0, y0, x1, y1) in film pixels.
pub type TileRect = (u32, u32, u32, u32);

/// Where a tile's pixels are: the tile, the film's origin in the sensor
/// image and the sample index its counts start from.
#[derive(Clone, Copy, Debug)]
pub struct TilePlace {
    /// The tile in film pixels.
    pub rect: TileRect,
    /// Film origin in the sensor image.
    pub origin: [u32; 2],
    /// Sample index of a pixel's count 0.
    pub first_sample: u64,
}

impl PathReuse<'_> {
    /// Renders the samples [`counts[k]`, `round_end`) of every pixel k of
    /// the tile (row-major, tile-local), each pixel's in index order,
    /// handing each pixel's estimate to `add(k, value)`. Returns the number
    /// of rays traced.
    /// Out of line: the render loop's code without reuse stays as it was.
    #[inline(never)]
    pub fn render_round<K: Kernel, S: Sampler>(
        &self,
        scene: &Scene,
        sampler: &mut S,
        place: TilePlace,
        counts: &[u64],
        round_end: u64,
        mut add: impl FnMut(usize, Rgb),
    ) -> u64 {
        let mut rays = 0;
        let (x0, y0, x1, y1) = place.rect;
        let width = (x1 - x0) as usize;
        // The tile in sensor-image pixels, and the image's size.
        let [origin_x, origin_y] = place.origin;
        let (tile_x, tile_y) = (origin_x + x0..origin_x + x1, origin_y + y0..origin_y + y1);
        let (image_width, image_height) = (scene.camera.width(), scene.camera.height());
        let block = self.block;
        let mut block_pixels: Vec<(Option<usize>, UVec2)> = Vec::with_capacity((block * block) as usize);
        let mut records: Vec<PathRecord> = Vec::with_capacity(block_pixels.capacity());
        let mut values: Vec<Rgb> = Vec::with_capacity(block_pixels.capacity());
        let mut reached = Vec::with_capacity(block_pixels.capacity());
        // Blocks are fixed in the sensor image (their corners at multiples
        // of the edge), so neither a tile's nor a crop's edges change which
        // pixels share paths: a block's pixels outside this tile are traced
        // here too, as partners whose own estimates are not kept (the same
        // paths: every sample's sampler is positioned on (pixel, index)).
        for by in (tile_y.start / block * block..tile_y.end).step_by(block as usize) {
            for bx in (tile_x.start / block * block..tile_x.end).step_by(block as usize) {
                block_pixels.clear();
                for y in by..(by + block).min(image_height) {
                    for x in bx..(bx + block).min(image_width) {
                        let inside = tile_x.contains(&x) && tile_y.contains(&y);
                        let k = inside.then(|| (y - tile_y.start) as usize * width + (x - tile_x.start) as usize);
                        block_pixels.push((k, UVec2::new(x, y)));
                    }
                }
                let start = block_pixels.iter().filter_map(|&(k, _)| k.map(|k| counts[k])).min().unwrap_or(round_end);
                for index in start..round_end {
                    records.clear();
                    for &(k, pixel) in &block_pixels {
                        // A pixel of the tile that already has this sample
                        // takes no part; a partner outside the tile always does.
                        if k.is_none_or(|k| counts[k] <= index) {
                            sampler.start_sample(pixel, place.first_sample + index);
                            records.push(self.trace::<K, S>(scene, pixel, sampler, &mut rays));
                        } else {
                            records.push(PathRecord::default());
                        }
                    }
                    combine::<K>(scene, &records, &mut values, &mut rays, &mut reached);
                    for (&(k, _), &value) in block_pixels.iter().zip(&values) {
                        if let Some(k) = k.filter(|&k| counts[k] <= index) {
                            add(k, value);
                        }
                    }
                }
            }
        }
        rays
    }

    /// Pixel `pixel`'s camera path (the sampler positioned on its sample),
    /// split at its second vertex.
    fn trace<K: Kernel, S: Sampler>(&self, scene: &Scene, pixel: UVec2, sampler: &mut S, rays: &mut u64) -> PathRecord {
        let offset = sampler.next_2d();
        let ray = scene.camera.sample_ray(pixel.as_vec2() + offset, sampler);
        let mut record = PathRecord::default();
        let value = if self.tracer.sample_emitters {
            self.tracer.trace::<K, S, Rgb, true, PathRecord>(scene, ray, sampler, rays, &(), &mut record)
        } else {
            self.tracer.trace::<K, S, Rgb, false, PathRecord>(scene, ray, sampler, rays, &(), &mut record)
        };
        match record.second {
            Some(_) => record.tail = value,
            None => record.head = value,
        }
        record
    }
}

/// The first vertex x of a pixel's path: where its BSDF was sampled.
#[derive(Clone, Copy, Debug)]
struct FirstVertex {
    p: Vec3,
    p_error: Vec3,
    /// Geometric normal.
    n: Vec3,
    shading: Frame,
    /// Direction toward the camera, in the shading frame.
    wi: Vec3,
    /// Index of its material in the scene (constant: a Lambert/Phong kernel).
    material: u32,
    /// Takes part in the sharing: a technique of its block (false for a
    /// black `diffuse` surface, whose f is 0 toward every point, such as
    /// an area light's: it would cost shadow rays and receive nothing).
    shares: bool,
}

/// The second vertex y: the point x's BSDF sample reached.
#[derive(Clone, Copy, Debug)]
struct SecondVertex {
    p: Vec3,
    p_error: Vec3,
    /// Geometric normal.
    n: Vec3,
    /// Shading normal (the side a diffuse BSDF reflects to).
    shading_n: Vec3,
    /// The material is `diffuse`: L_r(y → x) is the same for every x on one side.
    diffuse: bool,
    /// x's BSDF weight f·cos/p toward y.
    weight: Rgb,
}

/// One pixel sample's path, split at y (see the module documentation).
#[derive(Clone, Copy, Debug, Default)]
struct PathRecord {
    /// The own part: emission at x and y, NEE at x (the whole estimate
    /// when the path has no y).
    head: Rgb,
    /// L̂_r(y → x): what the path gathered from y on, without x's weight.
    tail: Rgb,
    first: Option<FirstVertex>,
    second: Option<SecondVertex>,
}

impl PathSplit<Rgb> for PathRecord {
    const SPLIT: bool = true;

    #[inline]
    fn first_vertex(&mut self, si: &SurfaceInteraction, material: &Material, material_index: u32) {
        self.first = Some(FirstVertex {
            p: si.p,
            p_error: si.p_error,
            n: si.n,
            shading: si.shading,
            wi: si.shading.to_local(si.wi),
            material: material_index,
            shares: !matches!(material.bsdf, Bsdf::Diffuse(d) if d.reflectance == Rgb::ZERO),
        });
    }

    #[inline]
    fn second_vertex(&mut self, si: &SurfaceInteraction, material: &Material, head: Rgb, weight: Rgb) {
        self.head = head;
        self.second = Some(SecondVertex {
            p: si.p,
            p_error: si.p_error,
            n: si.n,
            shading_n: si.shading.n,
            diffuse: matches!(material.bsdf, Bsdf::Diffuse(_)),
            weight,
        });
    }
}

/// The solid angle per area at y (|cos θ_y|/d², θ_y against y's normal
/// `n`) seen from `x`, and the unit direction x → y; `None` where x = y.
#[inline]
fn geometry(x: Vec3, y: Vec3, n: Vec3) -> Option<(f32, Vec3)> {
    let d = y - x;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0) {
        return None;
    }
    let w = d / dist2.sqrt();
    Some((n.dot(w).abs() / dist2, w))
}

/// Technique k's BSDF value f·cos and density, both per area at y
/// (× G = |cos θ_y|/d²), toward the point `y` (normal `n`); `None` where
/// both are 0.
#[inline]
fn toward<K: Kernel>(scene: &Scene, x: &FirstVertex, y: Vec3, n: Vec3) -> Option<(Rgb, f32)> {
    let (g, w) = geometry(x.p, y, n)?;
    let (f, pdf) = K::eval_pdf(&scene.materials[x.material as usize], x.wi, x.shading.to_local(w));
    (pdf > 0.0 || f != Rgb::ZERO).then_some((f * g, pdf * g))
}

/// A shadow ray from x toward the point `y` (error bound `y_error`, normal `n`).
#[inline]
fn shadow_ray(x: &FirstVertex, y: Vec3, y_error: Vec3, n: Vec3) -> Ray {
    let (p, p_error, shading) = (x.p, x.p_error, x.shading);
    let si = SurfaceInteraction {
        t: 0.0,
        p,
        p_error,
        n: x.n,
        shading,
        wi: Vec3::Z,
        shape: 0,
        triangle: 0,
        barycentric: Vec2::ZERO,
    };
    si.spawn_ray_to(y, y_error, n)
}

/// The block's estimates (`values`, one per record) from its paths
/// (module documentation); the shadow rays are counted into `rays`.
/// `reached` is a buffer: the techniques k reaching y_q, (k, f_k·G).
fn combine<K: Kernel>(
    scene: &Scene,
    records: &[PathRecord],
    values: &mut Vec<Rgb>,
    rays: &mut u64,
    reached: &mut Vec<(usize, Rgb)>,
) {
    values.clear();
    values.extend(records.iter().map(|r| r.head));
    for (q, record) in records.iter().enumerate() {
        let (Some(x_q), Some(y_q)) = (&record.first, &record.second) else { continue };
        if record.tail == Rgb::ZERO {
            continue;
        }
        let own = y_q.weight * record.tail;
        if !y_q.diffuse || !x_q.shares || records.len() == 1 {
            values[q] += own;
            continue;
        }
        let side = y_q.shading_n.dot(x_q.p - y_q.p);
        let Some((_, own_density)) = toward::<K>(scene, x_q, y_q.p, y_q.n) else {
            values[q] += own;
            continue;
        };
        let mut density_sum = own_density;
        reached.clear();
        for (k, other) in records.iter().enumerate() {
            let Some(x_k) = other.first.as_ref().filter(|x| k != q && x.shares) else { continue };
            if !(y_q.shading_n.dot(x_k.p - y_q.p) * side > 0.0) {
                continue;
            }
            let Some((f, density)) = toward::<K>(scene, x_k, y_q.p, y_q.n) else { continue };
            *rays += 1;
            if scene.occluded(&shadow_ray(x_k, y_q.p, y_q.p_error, y_q.n)) {
                continue;
            }
            density_sum += density;
            reached.push((k, f));
        }
        values[q] += own * (own_density / density_sum);
        let tail = record.tail / density_sum;
        for &(k, f) in reached.iter() {
            values[k] += f * tail;
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::sampling::IndependentSampler;
    use crate::scene::LambertPhongKernel;

    /// The camera inside a one-sided diffuse sphere (normals inward), with
    /// a diffuse and a Phong sphere inside it (occluders, glossy second
    /// vertices) and a point light: every path has second vertices.
    fn enclosure() -> crate::loader::LoadedScene {
        let xml = r#"<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="6"/></integrator>
            <sensor type="perspective"><float name="fov" value="70"/>
                <transform name="to_world"><lookat origin="0, 0, 2" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="12"/><integer name="height" value="10"/></film></sensor>
            <emitter type="point"><point name="position" x="0.5" y="1" z="1"/><float name="intensity" value="3"/></emitter>
            <shape type="sphere"><float name="radius" value="4"/><boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.6, 0.4"/></bsdf></shape>
            <shape type="sphere"><point name="center" x="-0.6" y="0" z="0"/><float name="radius" value="0.5"/>
                <bsdf type="diffuse"/></shape>
            <shape type="sphere"><point name="center" x="0.7" y="-0.2" z="0"/><float name="radius" value="0.5"/>
                <bsdf type="phong"><float name="exponent" value="20"/></bsdf></shape>
        </scene>"#;
        crate::loader::load_str(xml, Path::new("reuse-test.xml"), &[]).unwrap_or_else(|e| panic!("{e}"))
    }

    type Enclosure = LambertPhongKernel<false, false>;

    /// Renders samples [0, `samples`) of every pixel of the film as one
    /// tile with reuse in blocks of `block`; the values in order of `add`.
    fn reuse_values(loaded: &crate::loader::LoadedScene, block: u32, samples: u64) -> (Vec<Vec<Rgb>>, u64) {
        let Integrator::Path(tracer) = &loaded.integrator else { panic!("not path") };
        let scene = &loaded.scene;
        assert_eq!(scene.kernel_choice(), KernelChoice::LambertPhong { two_sided: false, area_lights: false });
        let (w, h) = (scene.camera.width(), scene.camera.height());
        let place = TilePlace { rect: (0, 0, w, h), origin: [0, 0], first_sample: 0 };
        let mut values = vec![Vec::new(); (w * h) as usize];
        let reuse = PathReuse { tracer, block };
        let counts = vec![0; values.len()];
        let mut sampler = IndependentSampler::new(9);
        let rays =
            reuse.render_round::<Enclosure, _>(scene, &mut sampler, place, &counts, samples, |k, v| values[k].push(v));
        (values, rays)
    }

    /// Blocks of 1 pixel give each pixel the path tracer's estimate (same
    /// random numbers; equal to rounding: the sum is split at y), in index
    /// order, and trace the same rays.
    #[test]
    fn blocks_of_one_pixel_are_the_path_tracer() {
        let loaded = enclosure();
        let Integrator::Path(tracer) = &loaded.integrator else { panic!("not path") };
        let (values, reuse_rays) = reuse_values(&loaded, 1, 4);
        let scene = &loaded.scene;
        let mut sampler = IndependentSampler::new(9);
        let mut rays = 0;
        let mut lit = 0;
        for (k, pixel_values) in values.iter().enumerate() {
            assert_eq!(pixel_values.len(), 4);
            let pixel = UVec2::new(k as u32 % scene.camera.width(), k as u32 / scene.camera.width());
            for (index, &value) in pixel_values.iter().enumerate() {
                sampler.start_sample(pixel, index as u64);
                let offset = sampler.next_2d();
                let ray = scene.camera.sample_ray(pixel.as_vec2() + offset, &mut sampler);
                let expected = tracer.li_in::<Enclosure, _>(scene, ray, &mut sampler, &mut rays);
                let tolerance = 1e-5 * expected.max_element().max(1e-3);
                assert!((value - expected).abs().max_element() <= tolerance, "pixel {k}: {value} vs {expected}");
                lit += (expected.max_element() > 0.0) as usize;
            }
        }
        assert_eq!(rays, reuse_rays);
        assert!(lit > values.len() * 3, "{lit} lit samples");
    }

    /// Reuse changes the estimates (the blocks share their paths) and
    /// traces the shadow rays between the blocks' first and second
    /// vertices: at most N(N − 1) per block of N pixels and index.
    #[test]
    fn blocks_share_paths_and_trace_their_visibility() {
        let loaded = enclosure();
        let (alone, alone_rays) = reuse_values(&loaded, 1, 2);
        let (shared, shared_rays) = reuse_values(&loaded, 2, 2);
        let differ = alone.iter().zip(&shared).filter(|(a, b)| a != b).count();
        assert!(differ > alone.len() / 2, "only {differ} pixels changed");
        let extra = shared_rays - alone_rays;
        assert!(extra > 0 && extra <= 2 * 30 * 4 * 3, "{extra} shadow rays");
        let mean = |v: &[Vec<Rgb>]| v.iter().flatten().sum::<Rgb>() / (2 * v.len()) as f32;
        assert!(
            mean(&shared).max_element() > 0.0 && (mean(&shared) / mean(&alone) - Rgb::ONE).abs().max_element() < 0.5
        );
    }

    /// A scene outside the Lambert/Phong kernels renders without reuse,
    /// and says so when the scene asks for reuse; the enclosure gets no
    /// warning, nor does the default block.
    #[test]
    fn reuse_outside_the_lambert_phong_kernels_is_a_warning() {
        let loaded = enclosure();
        let mut tracer = PathIntegrator { reuse: 2, reuse_asked: true, ..PathIntegrator::default() };
        assert!(reuse_warnings(&tracer, &loaded.scene).is_empty());
        let glossy = super::super::tests::scene_with("").scene;
        assert!(reuse_warnings(&tracer, &glossy).is_empty());
        let xml = r#"<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">
            <integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>
            <shape type="sphere"><bsdf type="roughplastic"/></shape></scene>"#;
        let plastic = crate::loader::load_str(xml, Path::new("reuse-test.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
        let warnings = reuse_warnings(&tracer, &plastic.scene);
        assert!(warnings.len() == 1 && warnings[0].contains("rendering without path reuse"), "{warnings:?}");
        tracer.reuse = 1;
        assert!(reuse_warnings(&tracer, &plastic.scene).is_empty());
        // The default block where it cannot apply: no warning.
        let default = PathIntegrator::default();
        assert!(default.reuse == DEFAULT_BLOCK && DEFAULT_BLOCK > 1 && !default.reuse_asked);
        assert!(reuse_warnings(&default, &plastic.scene).is_empty());
    }
}
