//! The animated preview of a frame sequence: an animated GIF of the frames'
//! 8-bit images (tonemapped as their PNGs are), encoded by the `image`
//! crate's GIF encoder (NeuQuant quantization to 256 colors per frame),
//! looping forever.

use std::path::Path;

use crate::diagnostic::Result;
use crate::film::{LdrFilm, RgbImage};
use crate::io::atomic::write_file;

/// Writes `frames` (one size) tonemapped by `ldr` to `path` as an animated
/// GIF showing each frame for `frame_ms` milliseconds (atomically).
pub fn write_gif(path: &Path, ldr: &LdrFilm, frames: &[RgbImage], frame_ms: u32) -> Result<()> {
    use ::image::codecs::gif::{GifEncoder, Repeat};
    use ::image::{Delay, Frame, RgbaImage};
    let delay = Delay::from_numer_denom_ms(frame_ms, 1);
    let rgba: Vec<Frame> = frames
        .iter()
        .map(|image| {
            let bytes = ldr.tonemap(image);
            let channels = bytes.len() / (image.width as usize * image.height as usize).max(1);
            let pixels: Vec<u8> = bytes
                .chunks_exact(channels.max(1))
                .flat_map(|c| match c {
                    [r, g, b] => [*r, *g, *b, 255],
                    [y, ..] => [*y, *y, *y, 255],
                    [] => [0, 0, 0, 255],
                })
                .collect();
            let buffer = RgbaImage::from_raw(image.width, image.height, pixels).unwrap_or_default();
            Frame::from_parts(buffer, 0, 0, delay)
        })
        .collect();
    write_file(path, |w| {
        let mut encoder = GifEncoder::new_with_speed(w, 10);
        encoder.set_repeat(Repeat::Infinite).and_then(|_| encoder.encode_frames(rgba)).map_err(std::io::Error::other)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two frames of 4×2 pixels: the file decodes to two frames of that
    /// size with the colors written (GIF quantization keeps a flat color).
    #[test]
    fn writes_a_decodable_looping_gif() {
        use ::image::AnimationDecoder;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.gif");
        let frame = |v: f32| RgbImage { width: 4, height: 2, pixels: vec![glam::Vec3::splat(v); 8] };
        write_gif(&path, &LdrFilm::default(), &[frame(0.0), frame(1.0)], 100).unwrap();
        let decoder =
            ::image::codecs::gif::GifDecoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()))
                .unwrap();
        let frames = decoder.into_frames().collect_frames().unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0].buffer().dimensions(), (4, 2));
        assert_eq!(frames[0].buffer().get_pixel(0, 0).0, [0, 0, 0, 255]);
        assert_eq!(frames[1].buffer().get_pixel(3, 1).0, [255, 255, 255, 255]);
    }
}
