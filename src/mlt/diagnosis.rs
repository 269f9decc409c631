//! Where an MLT image's error comes from: its squared error against a reference, split by
//! chain and by path class (Heckbert's notation, from the eye: `E D L` is a diffuse surface
//! lit directly, `E S S D L` a diffuse surface seen through glass, `E D S S L` a caustic),
//! and each mutation's acceptance per class of the path it mutated. Chapter 5's
//! comparison reports it next to an error image.
//!
//! **Per chain.** The chains are independent given the bootstrap, so the expected squared
//! error of the image is the sum over chains `k` of `Σ_p (J_k(p) - R(p) / K)²`, with `J_k`
//! chain `k`'s part of the image, `R` the reference and `K` the number of chains; each
//! chain's term over their sum is its share.
//!
//! **Per class.** Each pixel's squared error is split among the path classes in proportion
//! to their shares of that pixel's MLT value, so the shares sum to one and a blotch is
//! charged to the class that made it (a class missing from a pixel is charged nothing).

use std::collections::HashMap;

use crate::film::{Rgb, luminance};
use crate::render::vertex::Vertex;

/// The most inner vertices a class is named exactly with; longer paths form one class.
pub const EXACT_BOUNCES: usize = 6;

/// A path's class as a small code: `1 << n | bits` for `n ≤` [`EXACT_BOUNCES`] inner
/// vertices (bit `i` set if inner vertex `i`, from the eye, is specular), 0 for longer paths.
pub fn class_code(x: &[Vertex]) -> u32 {
    let n = x.len().saturating_sub(2);
    if n > EXACT_BOUNCES {
        return 0;
    }
    let bits = x[1..=n]
        .iter()
        .enumerate()
        .fold(0u32, |b, (i, v)| b | (u32::from(v.delta) << i));
    (1 << n) | bits
}

/// The name of a class code: `E`, then `S` or `D` per inner vertex from the eye, then `L`.
pub fn class_name(code: u32) -> String {
    if code == 0 {
        return format!("E, more than {EXACT_BOUNCES} bounces, L");
    }
    let n = 31 - code.leading_zeros() as usize;
    let mut s = String::from("E");
    for i in 0..n {
        s.push_str(if code >> i & 1 == 1 { " S" } else { " D" });
    }
    s.push_str(" L");
    s
}

/// What the diagnosis needs: the reference image and the pixels the error counts.
#[derive(Clone, Debug)]
pub struct ErrorProbe {
    /// The reference, linear RGB, row-major.
    pub reference: Vec<Rgb>,
    /// True for the pixels the error counts.
    pub mask: Vec<bool>,
}

/// One mutation's counts on paths of one class.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClassMutation {
    /// Proposals from paths of the class.
    pub proposals: u64,
    /// Of them, accepted.
    pub accepted: u64,
    /// Of them, not applicable to the path.
    pub not_applicable: u64,
}

/// A chain's record, accumulated while it runs.
#[derive(Clone, Debug, Default)]
pub struct ChainRecord {
    /// The chain's index.
    pub chain: usize,
    /// Its term of the squared error (see the module documentation).
    pub squared_error: f64,
    /// Steps made.
    pub steps: u64,
    /// Steps that moved the chain.
    pub accepted: u64,
    /// The class of its starting path.
    pub start_class: u32,
    /// The class it spent most steps in.
    pub main_class: u32,
}

/// The accumulators of one group of chains (merged in group order).
#[derive(Clone, Debug, Default)]
pub struct DiagnosisTally {
    /// Per class: its part of the image (unscaled splat sums).
    pub class_images: HashMap<u32, Vec<[f64; 3]>>,
    /// Per (class, mutation index): counts.
    pub class_mutations: HashMap<(u32, usize), ClassMutation>,
    /// Per chain.
    pub chains: Vec<ChainRecord>,
    /// The current chain's part of the image (unscaled) and the pixels it touched.
    chain_image: Vec<[f64; 3]>,
    touched: Vec<u32>,
    steps_in_class: HashMap<u32, u64>,
}

impl DiagnosisTally {
    /// An empty tally for an image of `pixels` pixels.
    pub fn new(pixels: usize) -> DiagnosisTally {
        DiagnosisTally {
            chain_image: vec![[0.0; 3]; pixels],
            ..Default::default()
        }
    }

    /// Adds a splat of colour `c` with weight `w` at pixel `p` of a path of class `code`.
    pub fn splat(&mut self, code: u32, p: usize, c: Rgb, w: f64) {
        let n = self.chain_image.len();
        let img = self
            .class_images
            .entry(code)
            .or_insert_with(|| vec![[0.0; 3]; n]);
        let ch = &mut self.chain_image[p];
        if *ch == [0.0; 3] {
            self.touched.push(p as u32);
        }
        for i in 0..3 {
            img[p][i] += c[i] * w;
            ch[i] += c[i] * w;
        }
    }

    /// Counts one step of mutation `m` from a path of class `code`.
    pub fn step(&mut self, code: u32, m: usize, accepted: bool, not_applicable: bool) {
        let e = self.class_mutations.entry((code, m)).or_default();
        e.proposals += 1;
        e.accepted += u64::from(accepted);
        e.not_applicable += u64::from(not_applicable);
        *self.steps_in_class.entry(code).or_default() += 1;
    }

    /// Closes chain `chain`: its squared-error term with the image scaled by `scale`
    /// against `probe`'s reference shared among `chains` chains, given
    /// `reference_term = Σ_p R(p)² / K²` over the kept pixels.
    #[allow(clippy::too_many_arguments)]
    pub fn end_chain(
        &mut self,
        chain: usize,
        start_class: u32,
        steps: u64,
        accepted: u64,
        probe: &ErrorProbe,
        scale: f64,
        chains: usize,
        reference_term: f64,
    ) {
        let k = chains as f64;
        let mut e = reference_term;
        for &p in &self.touched {
            let p = p as usize;
            let j = self.chain_image[p];
            if probe.mask[p] {
                for (jc, rc) in j.iter().zip(probe.reference[p]) {
                    let (jv, r) = (jc * scale, rc / k);
                    e += (jv - r) * (jv - r) - r * r;
                }
            }
            self.chain_image[p] = [0.0; 3];
        }
        self.touched.clear();
        let main_class = self
            .steps_in_class
            .iter()
            .max_by_key(|(c, n)| (**n, std::cmp::Reverse(**c)))
            .map_or(start_class, |(c, _)| *c);
        self.steps_in_class.clear();
        self.chains.push(ChainRecord {
            chain,
            squared_error: e.max(0.0),
            steps,
            accepted,
            start_class,
            main_class,
        });
    }

    /// Adds another group's tally.
    pub fn merge(&mut self, other: DiagnosisTally) {
        for (code, img) in other.class_images {
            match self.class_images.get_mut(&code) {
                Some(mine) => {
                    for (a, b) in mine.iter_mut().zip(&img) {
                        for i in 0..3 {
                            a[i] += b[i];
                        }
                    }
                }
                None => {
                    self.class_images.insert(code, img);
                }
            }
        }
        for (key, c) in other.class_mutations {
            let e = self.class_mutations.entry(key).or_default();
            e.proposals += c.proposals;
            e.accepted += c.accepted;
            e.not_applicable += c.not_applicable;
        }
        self.chains.extend(other.chains);
    }
}

/// `Σ_p R(p)² / K²` over the kept pixels: each chain's error term before its own splats.
pub fn reference_term(probe: &ErrorProbe, chains: usize) -> f64 {
    let k2 = (chains as f64).powi(2);
    probe
        .reference
        .iter()
        .zip(&probe.mask)
        .filter(|(_, m)| **m)
        .map(|(r, _)| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / k2)
        .sum()
}

/// A class's line of the diagnosis.
#[derive(Clone, Debug)]
pub struct ClassReport {
    /// Its name in Heckbert's notation.
    pub name: String,
    /// Its share of the MLT image's luminance (kept pixels).
    pub image_share: f64,
    /// Its share of the image's squared error.
    pub error_share: f64,
    /// Per mutation (by name): proposals from paths of the class, acceptance rate among
    /// those that applied, and the share that did not apply.
    pub mutations: Vec<(String, ClassMutation)>,
}

/// The whole diagnosis of a render.
#[derive(Clone, Debug)]
pub struct Diagnosis {
    /// The image's squared error summed over the kept pixels and channels.
    pub squared_error: f64,
    /// The classes, largest error share first.
    pub classes: Vec<ClassReport>,
    /// The chains, largest error term first (each term over their sum in `share`).
    pub chains: Vec<(ChainRecord, f64)>,
    /// The share of the chains' summed terms held by the worst 1% of chains.
    pub worst_chains_share: f64,
    /// The share of the squared error in the worst 1% of the kept pixels.
    pub worst_pixels_share: f64,
}

/// Builds the diagnosis from the merged tally, the image's scale, the final image and the
/// mutations' names.
pub fn diagnose(
    tally: &DiagnosisTally,
    scale: f64,
    image: &[Rgb],
    probe: &ErrorProbe,
    names: &[String],
) -> Diagnosis {
    // 1. Per pixel, the squared error; split among the classes by their share of the pixel.
    let kept: Vec<usize> = (0..image.len()).filter(|&p| probe.mask[p]).collect();
    let err: Vec<f64> = kept
        .iter()
        .map(|&p| {
            (0..3)
                .map(|i| (image[p][i] - probe.reference[p][i]).powi(2))
                .sum()
        })
        .collect();
    let squared_error: f64 = err.iter().sum();
    let mut codes: Vec<u32> = tally.class_images.keys().copied().collect();
    codes.sort_unstable();
    let mut error_of: HashMap<u32, f64> = HashMap::new();
    let mut lum_of: HashMap<u32, f64> = HashMap::new();
    for (q, &p) in kept.iter().enumerate() {
        let lums: Vec<(u32, f64)> = codes
            .iter()
            .map(|c| (*c, luminance(tally.class_images[c][p]).max(0.0) * scale))
            .collect();
        let total: f64 = lums.iter().map(|l| l.1).sum();
        for (c, l) in lums {
            *lum_of.entry(c).or_default() += l;
            if total > 0.0 {
                *error_of.entry(c).or_default() += err[q] * l / total;
            }
        }
    }
    // Summed in class order, so that the total (and every share) is the same run to run.
    let lum_total: f64 = codes.iter().filter_map(|c| lum_of.get(c)).sum();
    let mut classes: Vec<ClassReport> = codes
        .iter()
        .map(|&c| ClassReport {
            name: class_name(c),
            image_share: lum_of.get(&c).copied().unwrap_or(0.0) / lum_total.max(1e-300),
            error_share: error_of.get(&c).copied().unwrap_or(0.0) / squared_error.max(1e-300),
            mutations: names
                .iter()
                .enumerate()
                .filter_map(|(m, n)| {
                    tally
                        .class_mutations
                        .get(&(c, m))
                        .map(|s| (n.clone(), s.clone()))
                })
                .collect(),
        })
        .collect();
    classes.sort_by(|a, b| b.error_share.total_cmp(&a.error_share));
    // 2. The chains by their error terms.
    let chain_total: f64 = tally.chains.iter().map(|c| c.squared_error).sum();
    let mut chains: Vec<(ChainRecord, f64)> = tally
        .chains
        .iter()
        .map(|c| (c.clone(), c.squared_error / chain_total.max(1e-300)))
        .collect();
    chains.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.chain.cmp(&b.0.chain)));
    let worst = chains.len().div_ceil(100);
    let worst_chains_share = chains.iter().take(worst).map(|c| c.1).sum();
    // 3. The worst pixels.
    let mut sorted = err.clone();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let worst_pixels_share =
        sorted.iter().take(sorted.len().div_ceil(100)).sum::<f64>() / squared_error.max(1e-300);
    Diagnosis {
        squared_error,
        classes,
        chains,
        worst_chains_share,
        worst_pixels_share,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::vertex::VertexKind;
    use glam::DVec3;

    fn path(pattern: &str) -> Vec<Vertex> {
        let v = |delta, kind| Vertex {
            delta,
            kind,
            ..Vertex::camera(DVec3::ZERO)
        };
        let mut x = vec![Vertex::camera(DVec3::ZERO)];
        x.extend(pattern.chars().map(|c| v(c == 'S', VertexKind::Surface)));
        x.push(v(false, VertexKind::Light));
        x
    }

    #[test]
    fn classes_are_named_in_heckbert_notation() {
        for p in ["", "D", "DD", "SSD", "DSS", "SSDSS", "DDDDDD"] {
            let want: String = std::iter::once("E".to_string())
                .chain(p.chars().map(|c| c.to_string()))
                .chain(std::iter::once("L".to_string()))
                .collect::<Vec<_>>()
                .join(" ");
            assert_eq!(class_name(class_code(&path(p))), want);
        }
        assert_eq!(class_code(&path("DDDDDDD")), 0);
        assert!(class_name(0).contains("more than 6"));
        // Distinct patterns give distinct codes.
        assert_ne!(class_code(&path("SD")), class_code(&path("DS")));
        assert_ne!(class_code(&path("D")), class_code(&path("S")));
    }

    #[test]
    fn class_shares_are_the_same_run_to_run() {
        // Every tally's maps iterate in their own order; the shares must not depend on it.
        // Twenty classes whose luminances span 17 decades make a sum's bits depend on its order.
        let probe = ErrorProbe {
            reference: vec![[1.0; 3]; 1],
            mask: vec![true],
        };
        let shares = || {
            let mut t = DiagnosisTally::new(1);
            for c in 0..20u32 {
                t.splat(
                    c + 2,
                    0,
                    [1.0; 3],
                    10f64.powi(-(c as i32 % 17)) * (1.0 + c as f64 / 7.0),
                );
            }
            let d = diagnose(&t, 1.0, &[[0.5; 3]], &probe, &["m".into()]);
            let mut s: Vec<(String, u64)> = d
                .classes
                .iter()
                .map(|c| (c.name.clone(), c.image_share.to_bits()))
                .collect();
            s.sort();
            s
        };
        let first = shares();
        for _ in 0..16 {
            assert_eq!(shares(), first);
        }
    }

    #[test]
    fn chain_terms_and_class_shares_add_up() {
        // Two pixels, reference 1 in each; two chains; chain 0 puts 2 in pixel 0 (class A),
        // chain 1 puts 0.5 in pixel 1 (class B).
        let probe = ErrorProbe {
            reference: vec![[1.0; 3]; 2],
            mask: vec![true, true],
        };
        let rt = reference_term(&probe, 2);
        assert!((rt - 6.0 * 0.25).abs() < 1e-12);
        let mut t = DiagnosisTally::new(2);
        t.splat(3, 0, [1.0; 3], 2.0);
        t.step(3, 0, true, false);
        t.end_chain(0, 3, 1, 1, &probe, 1.0, 2, rt);
        t.splat(2, 1, [1.0; 3], 0.5);
        t.end_chain(1, 2, 1, 0, &probe, 1.0, 2, rt);
        // Chain 0: pixel 0 (2 - 0.5)² · 3 + pixel 1 0.25 · 3 = 7.5; chain 1: 0.75 + 0 = 0.75.
        assert!((t.chains[0].squared_error - 7.5).abs() < 1e-12);
        assert!((t.chains[1].squared_error - 0.75).abs() < 1e-12);
        let image = vec![[2.0; 3], [0.5; 3]];
        let d = diagnose(&t, 1.0, &image, &probe, &["m".into()]);
        assert!((d.squared_error - 3.75).abs() < 1e-12);
        let share: f64 = d.classes.iter().map(|c| c.error_share).sum();
        assert!((share - 1.0).abs() < 1e-12);
        assert_eq!(d.classes[0].name, "E S L");
        assert!((d.classes[0].error_share - 0.8).abs() < 1e-12);
        assert_eq!(d.chains[0].0.chain, 0);
        assert_eq!(d.classes[0].mutations[0].1.accepted, 1);
    }
}
