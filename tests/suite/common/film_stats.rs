//! Images against images: the mean luminance of a grid's regions over independent runs, the
//! z-scores of one set of runs against another, and the bound they must stay within.

use metropolis::film::{Film, luminance};

/// The mean luminance of each region of a `g × g` grid over `film`.
pub fn regions(film: &Film, g: usize) -> Vec<f64> {
    let (w, h) = (film.width(), film.height());
    let mut sums = vec![0.0; g * g];
    for (i, p) in film.pixels().iter().enumerate() {
        let (px, py) = (i % w, i / w);
        sums[(py * g / h) * g + px * g / w] += luminance(*p);
    }
    sums.iter()
        .map(|s| s * (g * g) as f64 / (w * h) as f64)
        .collect()
}

/// Per component of the runs' vectors: the mean over the runs and its standard error (from
/// the spread between runs).
pub fn mean_and_se(runs: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let n = runs.len() as f64;
    (0..runs[0].len())
        .map(|r| {
            let m = runs.iter().map(|v| v[r]).sum::<f64>() / n;
            let var = runs.iter().map(|v| (v[r] - m).powi(2)).sum::<f64>() / (n - 1.0);
            (m, (var / n).sqrt())
        })
        .collect()
}

/// Per region of a `g × g` grid: the mean luminance over independent renders `films` and
/// its standard error.
pub fn region_means(films: &[Film], g: usize) -> Vec<(f64, f64)> {
    let runs: Vec<Vec<f64>> = films.iter().map(|f| regions(f, g)).collect();
    mean_and_se(&runs)
}

/// The comparisons of [`z_scores`], each as its mean and standard error over `films`: the
/// whole image's mean first, then each region of a 3 × 3 grid.
pub fn comparisons(films: &[Film]) -> Vec<(f64, f64)> {
    let mut c = region_means(films, 1);
    c.extend(region_means(films, 3));
    c
}

/// The z-scores of `a` against `b` (independent runs of each) in each of the
/// [`comparisons`]; prints the largest standard error of `a` relative to its mean.
pub fn z_scores(a: &[Film], b: &[Film]) -> Vec<f64> {
    let (a, b) = (comparisons(a), comparisons(b));
    let worst = a.iter().map(|(m, se)| se / m).fold(0.0, f64::max);
    println!("  largest relative standard error of a region: {worst:.4}");
    a.iter()
        .zip(&b)
        .map(|(a, b)| (a.0 - b.0) / (a.1.powi(2) + b.1.powi(2)).sqrt())
        .collect()
}

/// The bound of the image comparisons: Student's t with `runs - 1` degrees of freedom at a
/// two-sided 1e-3 false-alarm rate per image, Bonferroni over its 10 comparisons (the whole
/// image and the 9 regions).
pub fn bound(runs: usize) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let t = StudentsT::new(0.0, 1.0, (runs - 1) as f64).unwrap();
    t.inverse_cdf(1.0 - 1e-3 / 2.0 / 10.0)
}

/// The name of comparison `r` of [`comparisons`].
pub fn region(r: usize) -> String {
    if r == 0 {
        "the image mean".into()
    } else {
        format!("region {}", r - 1)
    }
}

/// Asserts that `films` agree with `reference` in every one of the [`comparisons`], within
/// [`bound`], and that the comparison has power: each standard error of `films` under 5% of
/// its mean.
pub fn assert_agree(name: &str, films: &[Film], reference: &[Film]) {
    let bound = bound(films.len());
    let z = z_scores(films, reference);
    for (r, (z, (m, se))) in z.into_iter().zip(comparisons(films)).enumerate() {
        let rel = se / m;
        println!(
            "{name}, {}: z = {z:.2}, standard error {:.1}%",
            region(r),
            100.0 * rel
        );
        assert!(
            z.abs() < bound,
            "{name}: {} is off by {z:.2} standard errors (bound {bound:.2})",
            region(r)
        );
        assert!(rel < 0.05, "{name}: {} too noisy to test", region(r));
    }
}
