//! Extra film channels (arbitrary output variables) beside the RGB
//! statistics: what the `moment` and `aov` integrators write per sample.
//! Each pixel holds, per channel, the sum of its samples' values in f64,
//! added in sample-index order by the one thread that renders the pixel, so
//! the channels are the same bit for bit for any thread count; the pixel's
//! sample count is the film's ([`super::Film::count`]). (Unlike the RGB sums
//! they are not exact integers, so parts and render states do not carry
//! them: the render session renders integrators with AOVs whole.)

/// Per-pixel sums of the extra channels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AovLayers {
    /// The channel names, in order (Mitsuba's, e.g. `m2_path.X`).
    pub names: Vec<String>,
    /// Row-major pixels, `names.len()` sums each.
    pub sums: Vec<f64>,
}

impl AovLayers {
    /// Channels `names` for `pixels` pixels, without samples.
    pub fn new(names: Vec<String>, pixels: usize) -> Self {
        let sums = vec![0.0; names.len() * pixels];
        Self { names, sums }
    }

    /// Number of channels (0: none).
    pub fn channels(&self) -> usize {
        self.names.len()
    }

    /// Each channel's image of pixel means (0 for a pixel without samples),
    /// named; `count(i)` is pixel `i`'s sample count.
    pub fn means(&self, count: impl Fn(usize) -> u64) -> Vec<(String, Vec<f32>)> {
        let n = self.channels();
        let pixels = self.sums.len().checked_div(n).unwrap_or(0);
        (0..n)
            .map(|c| {
                let image = (0..pixels)
                    .map(|i| match count(i) {
                        0 => 0.0,
                        k => (self.sums[i * n + c] / k as f64) as f32,
                    })
                    .collect();
                (self.names[c].clone(), image)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::PixelStats;
    use super::*;
    use crate::math::Rgb;

    #[test]
    fn means_divide_by_each_pixels_count() {
        let mut layers = AovLayers::new(vec!["a.T".into(), "b.T".into()], 2);
        layers.sums.copy_from_slice(&[3.0, 6.0, 1.0, 1.0]);
        let mut pixels = vec![PixelStats::default(); 2];
        for _ in 0..3 {
            pixels[0].add(Rgb::ONE);
        }
        let means = layers.means(|i| pixels[i].count);
        assert_eq!(means, vec![("a.T".to_string(), vec![1.0, 0.0]), ("b.T".to_string(), vec![2.0, 0.0])]);
        assert_eq!(AovLayers::default().channels(), 0);
    }
}
