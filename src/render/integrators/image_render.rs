//! The image render loop shared by the integrators that estimate each pixel on its own
//! (path tracing, BDPT): an integrator takes one sample of one pixel ([`PixelIntegrator`]),
//! and [`render`] owns threads, passes, progress, cancellation and the films light tracing
//! splats onto, as pbrt-v4's `ImageTileIntegrator::Render` does around `Li` and Mitsuba 3's
//! `render_block` around `sample`. Pass `k` takes sample `k` of every pixel, so a render
//! stopped after `k` passes is the image of `k` samples per pixel; stopped within a pass,
//! each pixel is the mean of the `k` or `k + 1` samples it got, and the splats are scaled by
//! the samples taken. Book: chapter 5, *Sampling f with a path tracer*.

use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec3;
use rayon::prelude::*;

use crate::film::Film;
use crate::render::scene::Scene;

/// What the render loop needs from an integrator: one sample of one pixel.
pub trait PixelIntegrator: Sync {
    /// Memory a worker reuses from sample to sample (subpath storage, say).
    type Scratch: Default + Send;

    /// The scene rendered (its camera gives the image size).
    fn scene(&self) -> &Scene;

    /// The image size in pixels, `(width, height)`.
    fn resolution(&self) -> (usize, usize) {
        let cam = &self.scene().camera;
        (cam.width() as usize, cam.height() as usize)
    }

    /// Whether samples splat light-tracing contributions onto the film (each block then
    /// needs a film of its own).
    fn splats(&self) -> bool;

    /// Sample number `sample` of pixel `(px, py)`: returns the pixel's own estimate and
    /// adds any contribution that lands elsewhere to `splats` (unscaled: the render loop
    /// divides the splat film by the samples per pixel taken).
    fn evaluate_pixel_sample(
        &self,
        px: usize,
        py: usize,
        sample: usize,
        scratch: &mut Self::Scratch,
        splats: &mut Film,
    ) -> DVec3;
}

/// The number of blocks the pixels are cut into: runs of consecutive pixels, each rendered
/// in each pass by one task with its own splat film. The films are added in block order at
/// the end, and sample `s` of pixel `j` draws only from its own random stream, so the image
/// does not depend on the number of threads.
pub const BLOCKS: usize = 16;

/// The memory [`render`] takes for a `width × height` image, in bytes: the image, each
/// pixel's sum of estimates, and a splat film per block if the integrator `splats`.
pub fn memory(width: usize, height: usize, splats: bool) -> u64 {
    let film = Film::bytes(width, height);
    let blocks = if splats { BLOCKS as u64 } else { 0 };
    (2 + blocks) * film
}

/// A finished (or interrupted) render.
#[derive(Clone, Debug)]
pub struct Render {
    /// The image: per pixel the mean of the samples it got, plus the splats.
    pub film: Film,
    /// Rays traced (camera, bounce, shadow and connection rays).
    pub rays: u64,
    /// Samples taken, over all pixels.
    pub samples: u64,
    /// Passes completed: every pixel has at least this many samples.
    pub spp_done: usize,
    /// False if the cancel flag stopped the render early.
    pub complete: bool,
}

/// One block of consecutive pixels and what its task has rendered.
struct Block<S> {
    /// The first pixel (in row-major order) and one past the last.
    start: usize,
    end: usize,
    /// Per pixel, the sum of its own estimates.
    sums: Vec<DVec3>,
    /// Passes this block completed, and the pixels done in the pass after them.
    passes: usize,
    partial: usize,
    /// The light-tracing splats of this block's samples (1 × 1 for an integrator that
    /// does not splat).
    splats: Film,
    rays: u64,
    scratch: S,
}

/// Samples between two progress reports of a block.
const REPORT_EVERY: u64 = 256;

impl<S: Default + Send> Block<S> {
    /// Takes sample `pass` of each of the block's pixels, unless `cancel` stops it.
    fn render_pass<I: PixelIntegrator<Scratch = S>>(
        &mut self,
        integrator: &I,
        width: usize,
        pass: usize,
        progress: &(dyn Fn(u64) + Sync),
        cancel: &AtomicBool,
    ) {
        let rays0 = crate::render::scene::rays_on_this_thread();
        let mut unreported = 0;
        for j in self.start..self.end {
            if cancel.load(Ordering::Relaxed) {
                break;
            }
            let (px, py) = (j % width, j / width);
            self.sums[j - self.start] +=
                integrator.evaluate_pixel_sample(px, py, pass, &mut self.scratch, &mut self.splats);
            self.partial += 1;
            unreported += 1;
            if unreported == REPORT_EVERY {
                progress(unreported);
                unreported = 0;
            }
        }
        if unreported > 0 {
            progress(unreported);
        }
        if self.partial == self.end - self.start {
            self.passes += 1;
            self.partial = 0;
        }
        self.rays += crate::render::scene::rays_on_this_thread() - rays0;
    }

    /// The samples pixel `j` (of this block) got.
    fn count(&self, j: usize) -> usize {
        self.passes + usize::from(j - self.start < self.partial)
    }
}

// ANCHOR: render
/// Renders `spp` samples per pixel with `integrator`, in whole-image passes run in parallel
/// over the blocks. `progress` is called with the number of samples done since its last
/// call; `cancel` is checked before every sample.
///
/// # Panics
/// If the integrator's image is empty or larger than
/// [`film::MAX_SIDE`](crate::film::MAX_SIDE) on a side.
pub fn render<I: PixelIntegrator>(
    integrator: &I,
    spp: usize,
    progress: &(dyn Fn(u64) + Sync),
    cancel: &AtomicBool,
) -> Render {
    let (w, h) = integrator.resolution();
    let mut film = Film::new(w, h).expect("the camera's size is a valid film size");
    let pixels = w * h;
    let per_block = pixels.div_ceil(BLOCKS);
    let mut blocks: Vec<Block<I::Scratch>> = (0..pixels.div_ceil(per_block))
        .map(|b| {
            let (start, end) = (b * per_block, ((b + 1) * per_block).min(pixels));
            Block {
                start,
                end,
                sums: vec![DVec3::ZERO; end - start],
                passes: 0,
                partial: 0,
                splats: if integrator.splats() {
                    Film::new(w, h)
                } else {
                    Film::new(1, 1)
                }
                .expect("a valid size"),
                rays: 0,
                scratch: I::Scratch::default(),
            }
        })
        .collect();
    // 1. The passes, each over all blocks in parallel.
    let mut spp_done = 0;
    while spp_done < spp && !cancel.load(Ordering::Relaxed) {
        blocks
            .par_iter_mut()
            .for_each(|b| b.render_pass(integrator, w, spp_done, progress, cancel));
        if blocks.iter().any(|b| b.passes == spp_done) {
            break;
        }
        spp_done += 1;
    }
    // 2. The splats, added in block order and divided by the samples per pixel taken
    //    (each sample traced one light subpath for the whole image).
    let samples: u64 = blocks
        .iter()
        .map(|b| (b.passes * (b.end - b.start) + b.partial) as u64)
        .sum();
    if samples > 0 && integrator.splats() {
        for b in &blocks {
            film.merge(&b.splats).expect("same size");
        }
        film.scale(pixels as f64 / samples as f64);
    }
    // 3. Each pixel's own estimate: the mean of the samples it got.
    for b in &blocks {
        for j in b.start..b.end {
            let n = b.count(j);
            if n > 0 {
                let mean = b.sums[j - b.start] / n as f64;
                film.add(j % w, j / w, mean.to_array(), 1.0)
                    .expect("inside the image");
            }
        }
    }
    Render {
        film,
        rays: blocks.iter().map(|b| b.rays).sum(),
        samples,
        spp_done,
        complete: spp_done == spp,
    }
}
// ANCHOR_END: render
