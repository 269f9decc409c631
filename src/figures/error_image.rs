//! Error images: where a render is too bright or too dark against a reference, as a picture
//! beside the render. Red too bright, blue too dark, brighter in proportion to the error of
//! luminance up to full colour at a chosen error; every image measured against one reference
//! on one scale, so that the images of several methods compare. Chapters 3 and 4 show one
//! beside each render of the motion-blur scene, chapter 5 beside each method's render.

use serde::Serialize;

use crate::film::{Film, FilmError, luminance, srgb_decode};

// ANCHOR: error_image
/// The scale of the error images: brightness in proportion to the error, full red or blue
/// at an error of luminance `full` or more. `full` is a fraction of the reference's mean
/// luminance over the kept pixels (`--error-scale`), so every image measured against one
/// reference, one per method, shares the scale and shows which method errs where, and by
/// how much.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorScale {
    /// The smallest error shown at full intensity.
    pub full: f64,
    /// `full` as a fraction of the reference's mean luminance.
    pub full_over_mean: f64,
}

impl ErrorScale {
    /// The default `full_over_mean`: a quarter of the reference's mean luminance.
    pub const DEFAULT: f64 = 0.25;

    /// The scale of the errors against `reference` over the pixels `mask` keeps (all of
    /// them without one), full at `full_over_mean` times the reference's mean luminance
    /// there.
    pub fn of(reference: &Film, mask: Option<&[bool]>, full_over_mean: f64) -> ErrorScale {
        let kept: Vec<f64> = (reference.pixels().iter().enumerate())
            .filter(|(i, _)| mask.is_none_or(|m| m.get(*i).copied().unwrap_or(false)))
            .map(|(_, p)| luminance(*p))
            .collect();
        let mean = kept.iter().sum::<f64>() / kept.len().max(1) as f64;
        let mean = if mean > 0.0 && mean.is_finite() {
            mean
        } else {
            1.0
        };
        ErrorScale {
            full: full_over_mean * mean,
            full_over_mean,
        }
    }

    /// The intensity, 0 to 1, of an error of size `e`.
    pub fn intensity(&self, e: f64) -> f64 {
        (e / self.full).clamp(0.0, 1.0)
    }
}

/// The signed error of `film` against `reference` as a picture: red where the image is too
/// bright, blue where it is too dark (luminance), on `scale`; pixels `mask` leaves out are
/// grey. Its values are the intensities: write it at exposure 0.
pub fn error_image(
    film: &Film,
    reference: &Film,
    mask: Option<&[bool]>,
    scale: &ErrorScale,
) -> Result<Film, FilmError> {
    film.same_size(reference)?;
    film.check_finite()?;
    reference.check_finite()?;
    let (w, h) = (film.width(), film.height());
    if let Some(m) = mask
        && m.len() != w * h
    {
        return Err(FilmError {
            message: format!("the mask has {} entries for {} pixels", m.len(), w * h),
        });
    }
    let e: Vec<f64> = film
        .pixels()
        .iter()
        .zip(reference.pixels())
        .map(|(a, b)| luminance(*a) - luminance(*b))
        .collect();
    Film::from_fn(w, h, |x, y| {
        let i = y * w + x;
        if mask.is_some_and(|m| !m[i]) {
            return [0.2; 3];
        }
        // Stored as linear light, so that the PNG's encoded value is the intensity
        let v = srgb_decode(scale.intensity(e[i].abs()));
        if e[i] >= 0.0 {
            [v, 0.0, 0.0]
        } else {
            [0.0, 0.0, v]
        }
    })
}
// ANCHOR_END: error_image

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_scale_is_a_fixed_fraction_of_the_reference_mean() {
        // A reference of luminance 0.5 everywhere but one left-out pixel of 100
        let reference = Film::from_fn(4, 1, |x, _| [if x == 3 { 100.0 } else { 0.5 }; 3]).unwrap();
        let mask = [true, true, true, false];
        let scale = ErrorScale::of(&reference, Some(&mask), 0.25);
        assert!((scale.full - 0.25 * 0.5).abs() < 1e-12);
        assert_eq!(scale.full_over_mean, 0.25);
        assert_eq!(scale.intensity(0.0), 0.0);
        assert!((scale.intensity(scale.full / 4.0) - 0.25).abs() < 1e-12);
        assert!((scale.intensity(scale.full) - 1.0).abs() < 1e-12);
        assert_eq!(scale.intensity(1e9), 1.0);
        // Red too bright, blue too dark, grey left out; the PNG's value is the intensity
        let film = Film::from_fn(4, 1, |x, _| match x {
            0 => [0.5 + scale.full / 2.0; 3],
            1 => [0.5 - 2.0 * scale.full; 3],
            _ => [0.5; 3],
        })
        .unwrap();
        let image = error_image(&film, &reference, Some(&mask), &scale).unwrap();
        let bytes = image.to_srgb8(0.0).unwrap();
        assert!(bytes[0].abs_diff(128) <= 1 && bytes[1] == 0 && bytes[2] == 0);
        assert_eq!(&bytes[3..6], &[0, 0, 255]);
        assert_eq!(&bytes[6..9], &[0, 0, 0]);
        assert_eq!(bytes[9], bytes[11]);
    }

    #[test]
    fn without_a_mask_every_pixel_counts_and_shows() {
        let reference = Film::from_fn(2, 1, |x, _| [if x == 0 { 0.2 } else { 0.6 }; 3]).unwrap();
        let scale = ErrorScale::of(&reference, None, 0.5);
        assert!((scale.full - 0.5 * 0.4).abs() < 1e-12);
        let image = error_image(&reference, &reference, None, &scale).unwrap();
        assert_eq!(
            image.to_srgb8(0.0).unwrap(),
            vec![0; 6],
            "no error is black"
        );
    }

    #[test]
    fn a_black_reference_still_has_a_scale() {
        let reference = Film::new(3, 3).unwrap();
        let scale = ErrorScale::of(&reference, None, 0.25);
        assert_eq!(scale.full, 0.25);
        assert_eq!(scale.intensity(1e300), 1.0);
    }

    #[test]
    fn mismatched_films_masks_and_nan_are_errors() {
        let a = Film::new(4, 4).unwrap();
        let b = Film::new(4, 3).unwrap();
        let scale = ErrorScale::of(&a, None, 0.25);
        let e = error_image(&a, &b, None, &scale).unwrap_err();
        assert!(e.message.contains("different sizes"), "{e}");
        let e = error_image(&a, &a, Some(&[true; 3]), &scale).unwrap_err();
        assert!(e.message.contains("3 entries for 16 pixels"), "{e}");
        let mut nan = Film::new(4, 4).unwrap();
        nan.set(1, 2, [f64::NAN, 0.0, 0.0]).unwrap();
        assert!(error_image(&nan, &a, None, &scale).is_err());
    }
}
