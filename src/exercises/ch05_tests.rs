//! Tests of chapter 5's checkers: each accepts the reference solution and rejects known-wrong
//! answers.

use super::*;
use crate::exponential::ExponentialPerturbation;

fn solutions() -> LightTransportAnswers {
    LightTransportAnswers {
        geometry_term: solution::geometry_term,
        lambertian_pdf: solution::lambertian_pdf,
        light_pdf_solid_angle: solution::light_pdf_solid_angle,
        splat: solution::splat,
        split_density: solution::split_density,
        lens_offset: solution::lens_offset,
        lens_offset_density: solution::lens_offset_density,
    }
}

#[test]
fn every_exercise_passes_the_reference_solution() {
    super::super::assert_every_exercise_passes(EXERCISES, &solutions());
}

#[test]
fn checkers_pass_the_library_itself() {
    check_geometry_term(geometry_term).unwrap();
    check_lens_offset_density(|d, r1, r2| {
        let e = ExponentialPerturbation::new(r1, r2, 1.0, 1.0).unwrap();
        // The time factor of a fixed step is the probability 1/2 of each sign
        2.0 * e.offset_density(d[0], d[1], 1.0)
    })
    .unwrap();
}

#[test]
fn geometry_term_rejects_known_wrong_answers() {
    // Without the cosine at b
    let e = check_geometry_term(|a, b| {
        let d = b.p - a.p;
        let c = if a.is_on_surface() {
            a.n_geo.dot(d.normalize()).abs()
        } else {
            1.0
        };
        c / d.length_squared()
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("geometry_term(a, b) with a = a surface point at [0, 0, 0]")
            && e.contains("you returned 0.0426692")
            && e.contains("expected 0.035502958")
            && e.ends_with("you left out the cosine at b"),
        "{e}"
    );
    // A cosine at the pinhole too (its zero normal makes G vanish)
    let e = check_geometry_term(|a, b| {
        let d = b.p - a.p;
        let w = d.normalize();
        a.n_geo.dot(w).abs() * b.n_geo.dot(w).abs() / d.length_squared()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("a = the pinhole at [0, 1, 3]"), "{e}");
    assert!(e.contains("a pinhole has no surface"), "{e}");
    // Signed cosines
    let e = check_geometry_term(|a, b| {
        let w = (b.p - a.p).normalize();
        -solution::geometry_term(a, b) * a.n_geo.dot(w).signum()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("G is never negative"), "{e}");
    // The distance, not its square
    let e = check_geometry_term(|a, b| solution::geometry_term(a, b) * (b.p - a.p).length())
        .unwrap_err()
        .to_string();
    assert!(e.ends_with("not by its square"), "{e}");
    // Near grazing the tolerance still separates a missing cosine
    let e = check_geometry_term(|a, b| {
        let d = b.p - a.p;
        if d.y.abs() < 1e-6 {
            1.0 / d.length_squared()
        } else {
            solution::geometry_term(a, b)
        }
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("[1, 0, 0] with normal [-1, 0, 0]: you returned 1"),
        "{e}"
    );
}

#[test]
fn lambertian_pdf_rejects_known_wrong_answers() {
    // Signed cosine: negative where wo and wi are below the normal
    let e = check_lambertian_pdf(|wo, wi, n| {
        if wo.dot(n) * wi.dot(n) > 0.0 {
            wi.dot(n) / PI
        } else {
            0.0
        }
    })
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("lambertian_pdf(wo = [0, 0, -1], wi = [-0.8660254037844386, 0, -0.5], n = [0, 0, 1]): you returned -0.159"), "{e}");
    assert!(e.ends_with("a density is never negative: use |cos θi|, since the normal may face away from wo and wi"), "{e}");
    // Transmission: no test of the side
    let e = check_lambertian_pdf(|_, wi, n| wi.dot(n).abs() / PI)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("lambertian_pdf(wo = [0, 0, 1], wi = [-0.8660254037844386, 0, -0.5], n = [0, 0, 1]): you returned 0.159"), "{e}");
    assert!(
        e.ends_with("a Lambertian surface only reflects, so the density there is 0"),
        "{e}"
    );
    // One-sided: nothing when wo is below the normal
    let e = check_lambertian_pdf(|wo, wi, n| {
        if wo.dot(n) > 0.0 && wi.dot(n) > 0.0 {
            wi.dot(n) / PI
        } else {
            0.0
        }
    })
    .unwrap_err()
    .to_string();
    assert!(e.ends_with("you returned 0, expected 0.15915494309189535; the surface is two-sided: with wo below the normal, turn the normal to wo's side"), "{e}");
    // Without 1/π, uniform, the cosine of wo
    let e = check_lambertian_pdf(|wo, wi, n| PI * solution::lambertian_pdf(wo, wi, n))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("lambertian_pdf(wo = [0, 0, 1], wi = [0, 0, 1], n = [0, 0, 1]): you returned 1, expected 0.3183"), "{e}");
    assert!(
        e.ends_with("you left out the 1 / π: ∫ cos θ dω over the hemisphere is π"),
        "{e}"
    );
    let e = check_lambertian_pdf(|wo, wi, n| {
        if solution::lambertian_pdf(wo, wi, n) > 0.0 {
            0.5 / PI
        } else {
            0.0
        }
    })
    .unwrap_err()
    .to_string();
    assert!(e.ends_with("1 / (2π) is the density of uniform directions on the hemisphere; these are cosine-weighted"), "{e}");
    let e = check_lambertian_pdf(|wo, wi, n| {
        if solution::lambertian_pdf(wo, wi, n) > 0.0 {
            wo.dot(n).abs() / PI
        } else {
            0.0
        }
    })
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("lambertian_pdf(wo = [0, 0, 1], wi = [0.8660254037844386, 0, 0.5], n = [0, 0, 1]): you returned 0.3183"), "{e}");
    assert!(
        e.ends_with("the cosine is that of wi, the direction drawn, not that of wo"),
        "{e}"
    );
}

#[test]
fn light_pdf_solid_angle_rejects_known_wrong_answers() {
    fn dist2(a: DVec3, b: DVec3) -> f64 {
        (a - b).length_squared()
    }
    fn cos(p: DVec3, l: DVec3, n: DVec3) -> f64 {
        n.dot(p - l) / (p - l).length()
    }
    // The conversion the wrong way round
    let e = check_light_pdf_solid_angle(|pa, p, l, n| pa * cos(p, l, n).abs() / dist2(p, l))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("light_pdf_solid_angle(pdf_area = 0.25, p_ref = [0, 0, 2], p_light = [0, 0, 0], n_light = [0, 0, 1]): you returned 0.0625, expected 1;"), "{e}");
    assert!(
        e.ends_with("here it is the other way round: p_ω = p_A d² / |cos θ|"),
        "{e}"
    );
    // d, not d²
    let e = check_light_pdf_solid_angle(|pa, p, l, n| pa * dist2(p, l).sqrt() / cos(p, l, n).abs())
        .unwrap_err()
        .to_string();
    assert!(e.ends_with("you returned 0.5, expected 1; the solid angle falls with the square of the distance: d², not d"), "{e}");
    // Without the cosine: right straight above, wrong at 45°
    let e = check_light_pdf_solid_angle(|pa, p, l, _| pa * dist2(p, l))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("light_pdf_solid_angle(pdf_area = 0.25, p_ref = [2, 0, 2]"),
        "{e}"
    );
    assert!(e.ends_with("you left out the cosine at the light"), "{e}");
    // The signed cosine: negative behind the light
    let e = check_light_pdf_solid_angle(|pa, p, l, n| pa * dist2(p, l) / cos(p, l, n))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("light_pdf_solid_angle(pdf_area = 0.25, p_ref = [0, 1, -3]"),
        "{e}"
    );
    assert!(e.contains("a density is never negative"), "{e}");
    // Dividing by a zero cosine edge-on
    let e = check_light_pdf_solid_angle(|pa, p, l, n| pa * dist2(p, l) / cos(p, l, n).abs())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("light_pdf_solid_angle(pdf_area = 0.25, p_ref = [3, 1, 0], p_light = [0, 0, 0], n_light = [0, 0, 1]): you returned inf, expected 0"), "{e}");
    assert!(
        e.ends_with("return 0 rather than dividing by a zero cosine"),
        "{e}"
    );
}

#[test]
fn library_splat_is_the_closed_form() {
    for (b, w, h, n) in SPLAT_FILMS {
        for f in SPLAT_COLOURS {
            for weight in SPLAT_WEIGHTS {
                let lib = library_splat(b, w, h, n, f, weight);
                let y = luminance(f);
                for c in 0..3 {
                    let want = if y > 0.0 {
                        weight * b * (w * h) as f64 / n as f64 * f[c] / y
                    } else {
                        0.0
                    };
                    assert!(
                        (lib[c] - want).abs() <= 1e-14 * want.abs(),
                        "{lib:?} {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn splat_rejects_known_wrong_answers() {
    // Without P
    let e = check_splat(|b, _, n, f, w| solution::splat(b, 1, n, f, w))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("splat(b = 12.5, pixels = 6, mutations = 64, f = [0.5, 0.5, 0.5], w = 1)")
            && e.ends_with("you left out the number of pixels P"),
        "{e}"
    );
    // Divided by the mean of the channels
    let e = check_splat(|b, p, n, f, w| {
        let m = (f[0] + f[1] + f[2]) / 3.0;
        if m == 0.0 {
            return [0.0; 3];
        }
        f.map(|c| w * b * p as f64 / n as f64 * c / m)
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("f = [2.0, 0.0, 0.0], w = 1)"), "{e}");
    assert!(e.ends_with("not the mean of the channels"), "{e}");
    // Without the division by lum(f)
    let e = check_splat(|b, p, n, f, w| f.map(|c| w * b * p as f64 / n as f64 * c))
        .unwrap_err()
        .to_string();
    assert!(e.ends_with("you left out the division by lum(f)"), "{e}");
    // 0 / 0 for a black path
    let e = check_splat(|b, p, n, f, w| f.map(|c| w * b * p as f64 / n as f64 * c / luminance(f)))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("f = [0.0, 0.0, 0.0], w = 1): you returned [NaN"),
        "{e}"
    );
    assert!(
        e.contains("return zero rather than dividing by zero"),
        "{e}"
    );
    // Without w
    let e = check_splat(|b, p, n, f, _| solution::splat(b, p, n, f, 1.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("w = 0.25)") && e.ends_with("the weight w"),
        "{e}"
    );
}

#[test]
fn the_cornell_box_gives_diffuse_three_vertex_paths() {
    let scene = Scene::cornell_box(SPLIT_RESOLUTION).unwrap();
    let space = PathSpace::new(&scene, None);
    let mut r = rng::stream(5, 99);
    let p = three_vertex_path(&space, &mut r).unwrap();
    assert_eq!(p.vertices.len(), 3);
    assert!(p.lum > 0.0 && !p.vertices[1].delta);
    // The two spaces give different P_a (1/2 and 2/3), so max_vertices is tested
    assert_eq!(
        addition_probability(2, 2, false, 2, space.max_vertices),
        0.5
    );
    let short = PathSpace::new(&scene, Some(1));
    let pa = addition_probability(2, 2, false, 2, short.max_vertices);
    assert!((pa - 2.0 / 3.0).abs() < 1e-15, "{pa}");
}

#[test]
fn split_density_rejects_known_wrong_answers() {
    // The library's own demonstration of a wrong T: the split s = 0 (y1 from the light)
    // left out of the sum
    fn leave_out_light(space: &PathSpace<'_>, y: &[Vertex]) -> f64 {
        let m = Bidirectional {
            space,
            leave_out_split: Some(0),
        };
        let mut path = LightPath {
            vertices: y.to_vec(),
            ..LightPath::default()
        };
        space.evaluate(&mut path);
        match m.densities(&path, &path, 0, 2, 2) {
            Transition::Densities { forward, .. } => forward,
            _ => f64::NAN,
        }
    }
    let e = check_split_density(leave_out_light)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("split_density(space with max_vertices = 64, y) for path 0")
            && e.contains("you left out the split in which y1 is sampled from the light. Here P_d"),
        "{e}"
    );
    // Without the 1/2
    let e = check_split_density(|s, y| 2.0 * solution::split_density(s, y))
        .unwrap_err()
        .to_string();
    assert!(e.contains("you left out the 1/2"), "{e}");
    // The light's density per solid angle
    let e = check_split_density(|s, y| {
        let w21 = (y[1].p - y[2].p).normalize();
        let light_area = y[2].convert_density(light_pdf_dir(y[2].n_geo, w21), &y[1]);
        let pp = deletion_probability(2, 2) * addition_probability(2, 2, false, 2, s.max_vertices);
        solution::split_density(s, y) + pp * 0.5 * (light_pdf_dir(y[2].n_geo, w21) - light_area)
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("the light's density is per solid angle"), "{e}");
    // P_a for unlimited paths, whatever the space allows
    let e = check_split_density(|s, y| {
        let long = PathSpace {
            max_vertices: 64,
            ..s.clone()
        };
        solution::split_density(&long, y)
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("split_density(space with max_vertices = 3, y)")
            && e.contains("pass space.max_vertices"),
        "{e}"
    );
    // Without P_d and P_a
    let e = check_split_density(|s, y| {
        solution::split_density(s, y)
            / (deletion_probability(2, 2) * addition_probability(2, 2, false, 2, s.max_vertices))
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("(P_d) and this addition (P_a)"), "{e}");
}

#[test]
fn lens_offset_rejects_known_wrong_answers() {
    // Lengths uniform in [r1, r2]
    let e = check_lens_offset(|r1, r2, xi| {
        let r = r1 + (r2 - r1) * xi[0];
        let t = 2.0 * PI * xi[1];
        [r * t.cos(), r * t.sin()]
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with(
            "the lengths |d| of lens_offset(r1 = 0.1, r2 = 12.8, xi) are not log-uniform"
        ) && e.contains("false alarm 1.1e-4"),
        "{e}"
    );
    // The angle from the same uniform as the length
    let e = check_lens_offset(|r1, r2, xi| solution::lens_offset(r1, r2, [xi[0], xi[0]]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("are not independent"), "{e}");
    // Angles on half the circle only
    let e = check_lens_offset(|r1, r2, xi| solution::lens_offset(r1, r2, [xi[0], xi[1] / 2.0]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the directions of lens_offset(r1 = 0.1, r2 = 12.8, xi) are not uniform"),
        "{e}"
    );
    // The other inversion: the right distribution, short steps at ξ0 = 0
    let e = check_lens_offset(|r1, r2, xi| solution::lens_offset(r1, r2, [1.0 - xi[0], xi[1]]))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("lens_offset(r1 = 0.1, r2 = 12.8, xi = [0.0, 0.0714")
            && e.contains("but r2 (r1 / r2)^xi[0] = 12.8"),
        "{e}"
    );
    // Past r2
    let e = check_lens_offset(|r1, r2, xi| solution::lens_offset(r1, r2 * 1.01, xi))
        .unwrap_err()
        .to_string();
    assert!(e.ends_with("which is not in [r1, r2] = [0.1, 12.8]"), "{e}");
}

#[test]
fn lens_offset_density_rejects_known_wrong_answers() {
    // The length's density, without the 1 / (2π r)
    let e = check_lens_offset_density(|d, r1, r2| {
        let r = d[0].hypot(d[1]);
        if (r1..=r2).contains(&r) {
            1.0 / (r * (r2 / r1).ln())
        } else {
            0.0
        }
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("lens_offset_density(d, r1 = 0.1, r2 = 12.8) integrates to 16.44")
            && e.contains("not 1"),
        "{e}"
    );
    // Without the 2π
    let e =
        check_lens_offset_density(|d, r1, r2| 2.0 * PI * solution::lens_offset_density(d, r1, r2))
            .unwrap_err()
            .to_string();
    assert!(e.contains("integrates to 6.28318"), "{e}");
    // Uniform on the annulus: integrates to one, but puts the mass in the wrong rings
    let e = check_lens_offset_density(|d, r1, r2| {
        let r = d[0].hypot(d[1]);
        if (r1..=r2).contains(&r) {
            1.0 / (PI * (r2 * r2 - r1 * r1))
        } else {
            0.0
        }
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with(
            "lens_offset_density(d, r1 = 0.1, r2 = 12.8) integrates to one, but not in \
             the right places"
        ) && e.contains("the ring 0.100 ≤ |d| < 1.370"),
        "{e}"
    );
    // Not zero outside the annulus
    let e = check_lens_offset_density(|d, r1, r2| {
        let r = d[0].hypot(d[1]).max(r1);
        1.0 / (2.0 * PI * r * r * (r2 / r1).ln())
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("outside [r1, r2]"), "{e}");
}

#[test]
fn the_ring_integral_is_exact_for_the_density() {
    for (r1, r2) in LENS_RANGES {
        let i = ring_integral(solution::lens_offset_density, r1, r2, r1, r2, 4000);
        assert!((i - 1.0).abs() < 1e-9, "{r1} {r2}: {i}");
        let mid = (r1 * r2).sqrt();
        let half = ring_integral(solution::lens_offset_density, r1, r2, r1, mid, 100);
        assert!((half - 0.5).abs() < 1e-9, "{r1} {r2}: {half}");
    }
}
