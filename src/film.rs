//! The film: an RGB image accumulated in `f64` by chapters 3 and 5, compared by its
//! root-mean-square error ([`rmse`]) and written as PNG (8-bit sRGB, clamped, for looking at)
//! and OpenEXR (linear `f32`, the values themselves, for keeping references). Every write goes
//! to a temporary file that is then renamed; a NaN or infinite pixel is refused on write with
//! its position. Book: chapter 3, *Recording, filters and parallel chains*.

use std::io::Cursor;
use std::path::Path;

use crate::figures::output::write_atomic;

/// A linear RGB triple (an albedo, an intensity, a radiance or a pixel value).
pub type Rgb = [f64; 3];

// ANCHOR: luminance
/// The luminance Y of a linear RGB colour, with the Rec. 709 (sRGB) primaries' weights.
#[inline]
pub fn luminance(rgb: Rgb) -> f64 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}
// ANCHOR_END: luminance

/// An error building, comparing, reading or writing a film, saying what and where.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct FilmError {
    /// What went wrong.
    pub message: String,
}

fn error(message: impl Into<String>) -> FilmError {
    FilmError {
        message: message.into(),
    }
}

/// A PNG file's bytes for `width × height` pixels of row-major 8-bit RGB.
fn png_bytes(width: usize, height: usize, bytes: Vec<u8>) -> Result<Vec<u8>, FilmError> {
    let image = image::RgbImage::from_raw(width as u32, height as u32, bytes)
        .ok_or_else(|| error("internal: PNG buffer size mismatch"))?;
    let mut png = Vec::new();
    image
        .write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| error(e.to_string()))?;
    Ok(png)
}

/// A rectangle of a film's pixels: `width × height` of them from the corner `(x, y)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// The left column.
    pub x: usize,
    /// The top row.
    pub y: usize,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

/// The largest side a film may have (PNG and EXR store sizes in 32 bits; this also keeps
/// `width × height` far from overflow).
pub const MAX_SIDE: usize = 1 << 16;

/// An RGB image of `width × height` pixels holding sums of weighted samples.
///
/// Pixel `(px, py)` covers the square `[px, px + 1) × [py, py + 1)` of the image plane (u
/// right, v down), so a sample at a continuous point `(u, v)` lands in pixel `(⌊u⌋, ⌊v⌋)`:
/// this is the box reconstruction filter `h_j` of the deck, 1 inside pixel `j` and 0
/// elsewhere. The point `u = width` (or `v = height`) on the far border belongs to the last
/// pixel, so the whole closed image `[0, width] × [0, height]` is covered. The film stores
/// sums: a Metropolis image is its sum of weights times `b / N` (see [`Film::scale`]), a
/// stratified image its sum over the number of samples per pixel. Two films filled by two
/// threads add with [`Film::merge`].
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    width: usize,
    height: usize,
    pixels: Vec<Rgb>,
    outside: u64,
}

impl Film {
    /// A black film of `width × height` pixels; both sides in `1..=MAX_SIDE`.
    pub fn new(width: usize, height: usize) -> Result<Film, FilmError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(error(format!(
                "a film needs 1 to {MAX_SIDE} pixels on each side, got {width} × {height}"
            )));
        }
        Ok(Film {
            width,
            height,
            pixels: vec![[0.0; 3]; width * height],
            outside: 0,
        })
    }

    /// The memory a film of `width × height` pixels takes, in bytes.
    pub fn bytes(width: usize, height: usize) -> u64 {
        (width as u64 * height as u64).saturating_mul(std::mem::size_of::<Rgb>() as u64)
    }

    /// A film whose pixel `(px, py)` is `f(px, py)`.
    pub fn from_fn(
        width: usize,
        height: usize,
        mut f: impl FnMut(usize, usize) -> Rgb,
    ) -> Result<Film, FilmError> {
        let mut film = Film::new(width, height)?;
        for py in 0..height {
            for px in 0..width {
                film.pixels[py * width + px] = f(px, py);
            }
        }
        Ok(film)
    }

    /// The number of pixel columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The number of pixel rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The pixels in row-major order, top row first.
    pub fn pixels(&self) -> &[Rgb] {
        &self.pixels
    }

    /// The value of pixel `(px, py)`, or `None` outside the film.
    pub fn get(&self, px: usize, py: usize) -> Option<Rgb> {
        (px < self.width && py < self.height).then(|| self.pixels[py * self.width + px])
    }

    /// Sets pixel `(px, py)` to `rgb`.
    pub fn set(&mut self, px: usize, py: usize, rgb: Rgb) -> Result<(), FilmError> {
        let i = self.index(px, py)?;
        self.pixels[i] = rgb;
        Ok(())
    }

    fn index(&self, px: usize, py: usize) -> Result<usize, FilmError> {
        if px < self.width && py < self.height {
            Ok(py * self.width + px)
        } else {
            Err(error(format!(
                "pixel ({px}, {py}) is outside the {} × {} film",
                self.width, self.height
            )))
        }
    }

    /// Adds `weight × rgb` to pixel `(px, py)`.
    #[inline]
    pub fn add(&mut self, px: usize, py: usize, rgb: Rgb, weight: f64) -> Result<(), FilmError> {
        let i = self.index(px, py)?;
        let p = &mut self.pixels[i];
        for c in 0..3 {
            p[c] += weight * rgb[c];
        }
        Ok(())
    }

    // ANCHOR: splat
    /// Adds `weight × rgb` at the image point `(u, v)` with the box filter: into pixel
    /// `(⌊u⌋, ⌊v⌋)`, the far borders `u = width`, `v = height` going to the last pixel.
    /// A point outside `[0, width] × [0, height]` (or NaN) is in no pixel's filter support:
    /// it adds nothing, is counted in [`Film::outside_count`], and `false` is returned.
    #[inline]
    pub fn splat(&mut self, u: f64, v: f64, rgb: Rgb, weight: f64) -> bool {
        // Both sides are at most MAX_SIDE: through u32 the conversion is one instruction
        let (w, h) = (self.width as u32 as f64, self.height as u32 as f64);
        if !((0.0..=w).contains(&u) && (0.0..=h).contains(&v)) {
            self.outside += 1;
            return false;
        }
        // u, v ≥ 0 and at most MAX_SIDE here: the cast through i64 truncates exactly as a
        // cast to usize would, in fewer instructions (x86-64 has no direct f64 → u64)
        let px = (u as i64 as usize).min(self.width - 1);
        let py = (v as i64 as usize).min(self.height - 1);
        let p = &mut self.pixels[py * self.width + px];
        for c in 0..3 {
            p[c] += weight * rgb[c];
        }
        true
    }
    // ANCHOR_END: splat

    /// How many splats fell outside the image.
    pub fn outside_count(&self) -> u64 {
        self.outside
    }

    /// Multiplies every pixel by `s` (for example `b / N` for a Metropolis image).
    pub fn scale(&mut self, s: f64) {
        for p in &mut self.pixels {
            for c in p.iter_mut() {
                *c *= s;
            }
        }
    }

    /// Adds `other` pixel by pixel (two halves of a parallel render); sizes must match.
    pub fn merge(&mut self, other: &Film) -> Result<(), FilmError> {
        self.same_size(other)?;
        for (p, q) in self.pixels.iter_mut().zip(&other.pixels) {
            for c in 0..3 {
                p[c] += q[c];
            }
        }
        self.outside += other.outside;
        Ok(())
    }

    /// Makes the film black again (and its outside count zero), keeping its memory.
    pub fn clear(&mut self) {
        self.pixels.fill([0.0; 3]);
        self.outside = 0;
    }

    /// An error naming both sizes unless `other` is as wide and as tall as this film.
    pub(crate) fn same_size(&self, other: &Film) -> Result<(), FilmError> {
        if (self.width, self.height) != (other.width, other.height) {
            return Err(error(format!(
                "films of different sizes: {} × {} and {} × {}",
                self.width, self.height, other.width, other.height
            )));
        }
        Ok(())
    }

    /// The mean of each channel over all pixels.
    pub fn mean(&self) -> Rgb {
        let mut s = [0.0; 3];
        for p in &self.pixels {
            for c in 0..3 {
                s[c] += p[c];
            }
        }
        s.map(|x| x / self.pixels.len() as f64)
    }

    /// The first pixel with a NaN or infinite channel, as an error naming it.
    pub fn check_finite(&self) -> Result<(), FilmError> {
        match self
            .pixels
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            None => Ok(()),
            Some(i) => Err(error(format!(
                "pixel ({}, {}) is not finite: {:?}",
                i % self.width,
                i / self.width,
                self.pixels[i]
            ))),
        }
    }

    // ANCHOR: to_srgb8
    /// The image as 8-bit sRGB, row-major RGB bytes: each value times `2^exposure`,
    /// clamped to [0, 1], through the sRGB transfer curve, rounded.
    pub fn to_srgb8(&self, exposure: f64) -> Result<Vec<u8>, FilmError> {
        self.check_finite()?;
        if !exposure.is_finite() {
            return Err(error(format!("exposure must be finite, got {exposure}")));
        }
        let gain = exposure.exp2();
        let mut bytes = Vec::with_capacity(3 * self.pixels.len());
        for p in &self.pixels {
            for c in p {
                bytes.push((srgb_encode((c * gain).clamp(0.0, 1.0)) * 255.0 + 0.5) as u8);
            }
        }
        Ok(bytes)
    }
    // ANCHOR_END: to_srgb8

    /// The image as a PNG file's bytes: 8-bit sRGB of each value times `2^exposure` (see
    /// [`Film::to_srgb8`]).
    pub fn encode_png(&self, exposure: f64) -> Result<Vec<u8>, FilmError> {
        png_bytes(self.width, self.height, self.to_srgb8(exposure)?)
    }

    /// The image as an OpenEXR file's bytes: linear `f32` RGB. An error names the first
    /// pixel that is not finite or does not fit in `f32`.
    pub fn encode_exr(&self) -> Result<Vec<u8>, FilmError> {
        self.check_finite()?;
        let mut data = Vec::with_capacity(3 * self.pixels.len());
        for (i, p) in self.pixels.iter().enumerate() {
            for &c in p {
                let x = c as f32;
                if !x.is_finite() {
                    return Err(error(format!(
                        "pixel ({}, {}) = {c} does not fit in f32",
                        i % self.width,
                        i / self.width
                    )));
                }
                data.push(x);
            }
        }
        let image = image::Rgb32FImage::from_raw(self.width as u32, self.height as u32, data)
            .ok_or_else(|| error("internal: EXR buffer size mismatch"))?;
        let mut exr = Vec::new();
        image
            .write_to(&mut Cursor::new(&mut exr), image::ImageFormat::OpenExr)
            .map_err(|e| error(e.to_string()))?;
        Ok(exr)
    }

    /// Writes [`Film::encode_png`] to `path`, atomically.
    pub fn write_png(&self, path: &Path, exposure: f64) -> Result<(), FilmError> {
        let png = self
            .encode_png(exposure)
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))?;
        write_atomic(path, &png).map_err(|e| error(e.to_string()))
    }

    /// The pixels of `region` as a PNG file's bytes, each pixel a `scale × scale` square of
    /// its 8-bit sRGB value (nearest neighbour: enlarged, never smoothed), so that a figure
    /// shows the noise pixel for pixel. An error if the region is empty or leaves the film,
    /// or if `scale` is 0 or makes a side larger than [`MAX_SIDE`].
    pub fn encode_png_enlarged(
        &self,
        exposure: f64,
        region: Region,
        scale: usize,
    ) -> Result<Vec<u8>, FilmError> {
        let Region {
            x,
            y,
            width,
            height,
        } = region;
        let past = |a: usize, n: usize, side| a.checked_add(n).is_none_or(|end| end > side);
        if width == 0 || height == 0 || past(x, width, self.width) || past(y, height, self.height) {
            return Err(error(format!(
                "the region {width} × {height} at ({x}, {y}) is not inside the {} × {} film",
                self.width, self.height
            )));
        }
        if scale == 0
            || width
                .max(height)
                .checked_mul(scale)
                .is_none_or(|n| n > MAX_SIDE)
        {
            return Err(error(format!(
                "cannot enlarge {width} × {height} pixels {scale} times"
            )));
        }
        let srgb = self.to_srgb8(exposure)?;
        let mut bytes = Vec::with_capacity(3 * width * height * scale * scale);
        for py in y..y + height {
            let row = &srgb[3 * (py * self.width + x)..3 * (py * self.width + x + width)];
            for _ in 0..scale {
                for p in row.chunks_exact(3) {
                    for _ in 0..scale {
                        bytes.extend_from_slice(p);
                    }
                }
            }
        }
        png_bytes(width * scale, height * scale, bytes)
    }

    /// Writes [`Film::encode_png_enlarged`] to `path`, atomically.
    pub fn write_png_enlarged(
        &self,
        path: &Path,
        exposure: f64,
        region: Region,
        scale: usize,
    ) -> Result<(), FilmError> {
        let png = self
            .encode_png_enlarged(exposure, region, scale)
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))?;
        write_atomic(path, &png).map_err(|e| error(e.to_string()))
    }

    /// Writes [`Film::encode_exr`] to `path`, atomically.
    pub fn write_exr(&self, path: &Path) -> Result<(), FilmError> {
        let exr = self
            .encode_exr()
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))?;
        write_atomic(path, &exr).map_err(|e| error(e.to_string()))
    }

    /// Reads an OpenEXR file written by [`Film::write_exr`] (a cached reference image) and
    /// checks that it is `width × height` with finite values.
    pub fn read_exr(path: &Path, width: usize, height: usize) -> Result<Film, FilmError> {
        let fail =
            |e: &dyn std::fmt::Display| error(format!("cannot read {}: {e}", path.display()));
        let bytes = std::fs::read(path).map_err(|e| fail(&e))?;
        let image = image::load_from_memory_with_format(&bytes, image::ImageFormat::OpenExr)
            .map_err(|e| fail(&format!("not a readable EXR image ({e})")))?
            .into_rgb32f();
        let (w, h) = (image.width() as usize, image.height() as usize);
        if (w, h) != (width, height) {
            return Err(fail(&format!(
                "the image is {w} × {h} pixels, expected {width} × {height}"
            )));
        }
        let mut film = Film::new(width, height).map_err(|e| fail(&e))?;
        for (p, q) in film.pixels.iter_mut().zip(image.pixels()) {
            *p = q.0.map(f64::from);
        }
        film.check_finite().map_err(|e| fail(&e))?;
        Ok(film)
    }
}

/// The sRGB transfer function (linear → encoded), for `x` in [0, 1].
#[inline]
pub fn srgb_encode(x: f64) -> f64 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`srgb_encode`] (encoded → linear), for `x` in [0, 1].
#[inline]
pub fn srgb_decode(x: f64) -> f64 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

// ANCHOR: rmse
/// The root-mean-square error between two films of the same size,
/// `sqrt( Σ_j Σ_c (a_jc − b_jc)² / (3 n) )` over the `n` pixels `j` (all of them, or those
/// where `mask` is true) and the three channels `c`. The mask, if given, has one entry per
/// pixel in row-major order and must select at least one pixel.
pub fn rmse(a: &Film, b: &Film, mask: Option<&[bool]>) -> Result<f64, FilmError> {
    a.same_size(b)?;
    a.check_finite()?;
    b.check_finite()?;
    if let Some(m) = mask
        && m.len() != a.pixels.len()
    {
        return Err(error(format!(
            "the mask has {} entries for {} pixels",
            m.len(),
            a.pixels.len()
        )));
    }
    let mut sum = 0.0;
    let mut n = 0usize;
    for (i, (p, q)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        n += 1;
        for c in 0..3 {
            sum += (p[c] - q[c]) * (p[c] - q[c]);
        }
    }
    if n == 0 {
        return Err(error("the mask selects no pixel"));
    }
    Ok((sum / (3 * n) as f64).sqrt())
}
// ANCHOR_END: rmse

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder for one test's files, removed when the test ends.
    fn temp_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("metropolis-film-{name}-"))
            .tempdir()
            .unwrap()
    }

    #[test]
    fn luminance_uses_rec709_weights() {
        assert_eq!(luminance([1.0, 0.0, 0.0]), 0.2126);
        assert_eq!(luminance([0.0, 1.0, 0.0]), 0.7152);
        assert_eq!(luminance([0.0, 0.0, 2.0]), 0.1444);
        assert!((luminance([0.5; 3]) - 0.5).abs() < 1e-15);
        assert_eq!(luminance([0.0; 3]), 0.0);
    }

    #[test]
    fn zero_or_huge_size_is_an_error() {
        assert!(Film::new(0, 3).is_err());
        assert!(Film::new(3, 0).is_err());
        assert!(Film::new(MAX_SIDE + 1, 1).is_err());
        assert!(Film::new(2, 3).is_ok());
    }

    #[test]
    fn add_splat_borders_and_outside() {
        let mut f = Film::new(4, 3).unwrap();
        f.add(1, 2, [1.0, 2.0, 3.0], 0.5).unwrap();
        assert_eq!(f.get(1, 2), Some([0.5, 1.0, 1.5]));
        assert!(f.add(4, 0, [1.0; 3], 1.0).is_err());
        assert!(f.add(0, 3, [1.0; 3], 1.0).is_err());
        assert_eq!(f.get(4, 0), None);
        // The four corners of the closed image land in the four corner pixels.
        assert!(f.splat(0.0, 0.0, [1.0; 3], 1.0));
        assert!(f.splat(4.0, 0.0, [2.0; 3], 1.0));
        assert!(f.splat(0.0, 3.0, [4.0; 3], 1.0));
        assert!(f.splat(4.0, 3.0, [8.0; 3], 1.0));
        assert_eq!(f.get(0, 0), Some([1.0; 3]));
        assert_eq!(f.get(3, 0), Some([2.0; 3]));
        assert_eq!(f.get(0, 2), Some([4.0; 3]));
        assert_eq!(f.get(3, 2), Some([8.0; 3]));
        // Just below an integer stays in the lower pixel; the integer starts the next one.
        assert!(f.splat(1.0 - 1e-12, 1.0, [16.0; 3], 1.0));
        assert_eq!(f.get(0, 1), Some([16.0; 3]));
        // Outside or NaN: nothing added, counted.
        let before = f.clone();
        assert!(!f.splat(-1e-300, 1.0, [1.0; 3], 1.0));
        assert!(!f.splat(4.0 + 1e-12, 1.0, [1.0; 3], 1.0));
        assert!(!f.splat(1.0, f64::NAN, [1.0; 3], 1.0));
        assert_eq!(f.pixels(), before.pixels());
        assert_eq!(f.outside_count(), 3);
    }

    #[test]
    fn scale_merge_and_mean() {
        let mut a = Film::from_fn(2, 2, |x, y| [x as f64, y as f64, 1.0]).unwrap();
        let b = Film::from_fn(2, 2, |_, _| [1.0, 1.0, 1.0]).unwrap();
        a.merge(&b).unwrap();
        a.scale(2.0);
        assert_eq!(a.get(1, 0), Some([4.0, 2.0, 4.0]));
        assert_eq!(a.mean(), [3.0, 3.0, 4.0]);
        assert!(a.merge(&Film::new(2, 3).unwrap()).is_err());
        // Cleared, it is a new black film again: pixels and the outside count
        assert!(!a.splat(5.0, 0.5, [1.0; 3], 1.0));
        assert_eq!(a.outside_count(), 1);
        a.clear();
        assert_eq!(a.pixels(), Film::new(2, 2).unwrap().pixels());
        assert_eq!(a.outside_count(), 0);
    }

    #[test]
    fn rmse_identical_is_zero_and_known_differences_match() {
        let a = Film::from_fn(3, 2, |x, y| [x as f64, y as f64, 0.25]).unwrap();
        assert_eq!(rmse(&a, &a, None).unwrap(), 0.0);
        // One pixel off by (3, 0, 4) among 6: sqrt(25 / 18).
        let mut b = a.clone();
        b.add(2, 1, [3.0, 0.0, 4.0], 1.0).unwrap();
        let expect = (25.0f64 / 18.0).sqrt();
        assert!((rmse(&a, &b, None).unwrap() - expect).abs() < 1e-15);
        // Every pixel off by 0.5 in the green channel only: sqrt(0.25 / 3).
        let c = Film::from_fn(3, 2, |x, y| [x as f64, y as f64 + 0.5, 0.25]).unwrap();
        assert!((rmse(&a, &c, None).unwrap() - (0.25f64 / 3.0).sqrt()).abs() < 1e-15);
        // A mask keeping only the changed pixel: sqrt(25 / 3); excluding it: 0.
        let mut mask = vec![false; 6];
        mask[5] = true;
        assert!((rmse(&a, &b, Some(&mask)).unwrap() - (25.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let inverse: Vec<bool> = mask.iter().map(|m| !m).collect();
        assert_eq!(rmse(&a, &b, Some(&inverse)).unwrap(), 0.0);
        // Bad masks and sizes.
        assert!(rmse(&a, &b, Some(&[false; 6])).is_err());
        assert!(rmse(&a, &b, Some(&[true; 5])).is_err());
        assert!(rmse(&a, &Film::new(2, 3).unwrap(), None).is_err());
    }

    #[test]
    fn exr_round_trip_keeps_values_above_one() {
        let tmp = temp_dir("exr");
        let dir = tmp.path();
        let path = dir.join("ref.exr");
        let film = Film::from_fn(5, 3, |x, y| {
            [
                0.1 * x as f64,
                1e4 + y as f64 * 0.375,
                3.0e-7 * (1 + x + y) as f64,
            ]
        })
        .unwrap();
        film.write_exr(&path).unwrap();
        let back = Film::read_exr(&path, 5, 3).unwrap();
        for (p, q) in film.pixels().iter().zip(back.pixels()) {
            for c in 0..3 {
                assert_eq!(q[c], p[c] as f32 as f64, "{p:?} read back as {q:?}");
            }
        }
        assert!(back.get(4, 2).unwrap()[1] > 1.0);
        // No temporary file is left beside it.
        let names: Vec<_> = std::fs::read_dir(dir).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn exr_read_errors_are_clear() {
        let tmp = temp_dir("exr-errors");
        let dir = tmp.path();
        let missing = dir.join("missing.exr");
        let e = Film::read_exr(&missing, 2, 2).unwrap_err();
        assert!(e.message.contains("missing.exr"), "{e}");
        let corrupt = dir.join("corrupt.exr");
        std::fs::write(&corrupt, b"not an exr file at all").unwrap();
        let e = Film::read_exr(&corrupt, 2, 2).unwrap_err();
        assert!(e.message.contains("not a readable EXR"), "{e}");
        let good = dir.join("good.exr");
        Film::new(3, 2).unwrap().write_exr(&good).unwrap();
        let e = Film::read_exr(&good, 2, 3).unwrap_err();
        assert!(
            e.message.contains("3 × 2") && e.message.contains("expected 2 × 3"),
            "{e}"
        );
    }

    #[test]
    fn png_decodes_to_the_srgb_values() {
        let tmp = temp_dir("png");
        let dir = tmp.path();
        let path = dir.join("image.png");
        let film = Film::from_fn(3, 2, |x, y| match (x, y) {
            (0, 0) => [0.0, 0.5, 1.0],
            (1, 0) => [2.0, -1.0, 0.002],
            _ => [0.25, 0.25, 0.25],
        })
        .unwrap();
        film.write_png(&path, 0.0).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), (3, 2));
        // sRGB(0.5) = 0.7354 → 188; values above 1 and below 0 clamp; 0.002 is on the
        // linear segment: 12.92 × 0.002 × 255 = 6.59 → 7.
        assert_eq!(img.get_pixel(0, 0).0, [0, 188, 255]);
        assert_eq!(img.get_pixel(1, 0).0, [255, 0, 7]);
        assert_eq!(img.get_pixel(2, 1).0, [137, 137, 137]);
        // One stop of exposure doubles the linear value: 0.25 → 0.5 → 188.
        assert_eq!(film.to_srgb8(1.0).unwrap()[3 * 5], 188);
    }

    #[test]
    fn an_enlarged_region_repeats_each_pixel_in_a_square() {
        let tmp = temp_dir("enlarged");
        let dir = tmp.path();
        let path = dir.join("crop.png");
        // Every pixel a different grey, so a square taken from the wrong pixel shows
        let film = Film::from_fn(5, 4, |x, y| [(x + 5 * y) as f64 / 20.0; 3]).unwrap();
        let region = Region {
            x: 1,
            y: 2,
            width: 3,
            height: 2,
        };
        film.write_png_enlarged(&path, 0.0, region, 3).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), (9, 6));
        let srgb = film.to_srgb8(0.0).unwrap();
        for (i, j, p) in img.enumerate_pixels() {
            let (x, y) = (1 + i as usize / 3, 2 + j as usize / 3);
            let k = 3 * (x + 5 * y);
            assert_eq!(p.0, [srgb[k], srgb[k + 1], srgb[k + 2]], "({i}, {j})");
        }
        // Scale 1 over the whole film is the plain PNG
        let whole = Region {
            x: 0,
            y: 0,
            width: 5,
            height: 4,
        };
        assert_eq!(
            film.encode_png_enlarged(0.0, whole, 1).unwrap(),
            film.encode_png(0.0).unwrap()
        );
    }

    #[test]
    fn an_enlarged_region_outside_the_film_or_of_scale_zero_is_an_error() {
        let film = Film::new(5, 4).unwrap();
        let at = |x, y, width, height| Region {
            x,
            y,
            width,
            height,
        };
        for r in [
            at(3, 0, 3, 1),
            at(0, 4, 1, 1),
            at(0, 0, 0, 2),
            at(usize::MAX, 0, 2, 1),
        ] {
            let e = film.encode_png_enlarged(0.0, r, 2).unwrap_err();
            assert!(
                e.message.contains("not inside the 5 × 4 film"),
                "{r:?}: {e}"
            );
        }
        let e = film
            .encode_png_enlarged(0.0, at(0, 0, 2, 2), 0)
            .unwrap_err();
        assert!(e.message.contains("enlarge 2 × 2 pixels 0 times"), "{e}");
        let e = film
            .encode_png_enlarged(0.0, at(0, 0, 2, 2), MAX_SIDE)
            .unwrap_err();
        assert!(e.message.contains("times"), "{e}");
    }

    #[test]
    fn non_finite_pixels_are_refused_on_write() {
        let tmp = temp_dir("nan");
        let dir = tmp.path();
        let mut film = Film::new(4, 2).unwrap();
        film.set(2, 1, [0.0, f64::NAN, 0.0]).unwrap();
        let e = film.write_png(&dir.join("a.png"), 0.0).unwrap_err();
        assert!(e.message.contains("pixel (2, 1)"), "{e}");
        assert!(film.write_exr(&dir.join("a.exr")).is_err());
        assert!(rmse(&film, &Film::new(4, 2).unwrap(), None).is_err());
        film.set(2, 1, [0.0, 1e300, 0.0]).unwrap();
        let e = film.write_exr(&dir.join("a.exr")).unwrap_err();
        assert!(e.message.contains("does not fit in f32"), "{e}");
        assert_eq!(std::fs::read_dir(dir).unwrap().count(), 0);
    }
}
