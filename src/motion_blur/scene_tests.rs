//! Tests of chapter 3's scene: intersections at the extremes, validation, and the radiance
//! against closed forms.

use super::*;

fn solid(c: f64) -> Texture {
    Texture::Solid([c; 3])
}

/// A camera at the origin looking along +z, 64 × 48 pixels.
fn camera_z() -> MotionCamera {
    MotionCamera::new(DVec3::ZERO, DVec3::Z, DVec3::Y, 60.0, 64, 48).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn moving_sphere_distance_at_t_0_half_1_matches_closed_form() {
    // Crossing the ray sideways: centre x(t) = −1 + 2t at z = 5, radius 1.5; the ray
    // along +z meets it at 5 − sqrt(r² − x²).
    let across = MovingSphere {
        center0: DVec3::new(-1.0, 0.0, 5.0),
        center1: DVec3::new(1.0, 0.0, 5.0),
        radius: 1.5,
        texture: solid(0.5),
    };
    // Receding along the ray: centre z(t) = 5 + 4t, radius 1: 4 + 4t.
    let receding = MovingSphere {
        center0: DVec3::new(0.0, 0.0, 5.0),
        center1: DVec3::new(0.0, 0.0, 9.0),
        radius: 1.0,
        texture: solid(0.5),
    };
    // Leaving the ray: centre x(t) = 3t, radius 1: hit while x < 1, missed at t ≥ 1/3.
    let leaving = MovingSphere {
        center0: DVec3::new(0.0, 0.0, 5.0),
        center1: DVec3::new(3.0, 0.0, 5.0),
        radius: 1.0,
        texture: solid(0.5),
    };
    for t in [0.0, 0.5, 1.0] {
        let ray = MotionRay {
            o: DVec3::ZERO,
            d: DVec3::Z,
            time: t,
        };
        let x: f64 = -1.0 + 2.0 * t;
        let d = across.intersect(&ray, f64::INFINITY).unwrap();
        assert!(close(d, 5.0 - (2.25 - x * x).sqrt(), 1e-14), "t = {t}: {d}");
        let d = receding.intersect(&ray, f64::INFINITY).unwrap();
        assert!(close(d, 4.0 + 4.0 * t, 1e-14), "t = {t}: {d}");
        let hit = leaving.intersect(&ray, f64::INFINITY);
        if t == 0.0 {
            assert!(close(hit.unwrap(), 4.0, 1e-14));
        } else {
            assert_eq!(hit, None, "t = {t}");
        }
        // Through the scene and camera: the centre pixel looks along +z.
        let scene = MotionScene::new(camera_z(), vec![across], None, vec![]).unwrap();
        let cam_ray = scene.camera().ray(32.0, 24.0, t);
        let hit = scene.intersect(&cam_ray).unwrap();
        assert!(close(hit.distance, 5.0 - (2.25 - x * x).sqrt(), 1e-14));
        // The normal points from the centre to the hit point, towards the camera.
        let expect = (hit.point - across.center(t)) / 1.5;
        assert!((hit.normal - expect).length() < 1e-14 && hit.normal.z < 0.0);
    }
}

#[test]
fn camera_maps_image_points_to_the_closed_form_directions() {
    // Looking along +z with y up (right-handed), the image's right is −x. The ray
    // through (u, v) points along (−(2u/w − 1) a τ, (1 − 2v/h) τ, 1) with a = w / h and
    // τ = tan(fov / 2).
    let c = camera_z();
    let tau = 30f64.to_radians().tan();
    for (u, v) in [
        (0.0, 0.0),
        (64.0, 0.0),
        (0.0, 48.0),
        (64.0, 48.0),
        (16.0, 36.0),
    ] {
        let d = c.ray(u, v, 0.25).d;
        let e = DVec3::new(
            -(2.0 * u / 64.0 - 1.0) * (64.0 / 48.0) * tau,
            (1.0 - 2.0 * v / 48.0) * tau,
            1.0,
        )
        .normalize();
        assert!((d - e).length() < 1e-15, "({u}, {v}): {d} vs {e}");
    }
    let r = c.ray(10.0, 10.0, 0.25);
    assert_eq!((r.o, r.time), (DVec3::ZERO, 0.25));
}

#[test]
fn an_unoccluded_ground_has_no_shadow_acne() {
    // Only a ground plane and a light above it: every pixel that sees the ground is
    // lit. Without the offset of the shadow ray's origin, rounding puts about half the
    // hit points just below the plane, and they shadow themselves.
    let camera = MotionCamera::new(
        DVec3::new(0.3, 1.7, -4.1),
        DVec3::new(0.2, 0.0, 3.0),
        DVec3::Y,
        50.0,
        64,
        48,
    )
    .unwrap();
    let ground = Some(Ground {
        height: 0.37,
        texture: solid(0.5),
    });
    let light = PointLight {
        position: DVec3::new(1.3, 4.1, 2.9),
        intensity: [1.0; 3],
    };
    let scene = MotionScene::new(camera, vec![], ground, vec![light]).unwrap();
    let (mut seen, mut dark) = (0, 0);
    for py in 0..48 {
        for px in 0..64 {
            let (u, v) = (px as f64 + 0.37, py as f64 + 0.61);
            if scene.intersect(&scene.camera().ray(u, v, 0.5)).is_some() {
                seen += 1;
                dark += (scene.radiance(u, v, 0.5)[0] == 0.0) as usize;
            }
        }
    }
    assert!(seen > 1000, "the ground is seen by only {seen} pixels");
    assert_eq!(dark, 0, "{dark} of {seen} ground pixels shadow themselves");
}

#[test]
fn intersection_respects_s_max_and_inside_origin() {
    let s = MovingSphere {
        center0: DVec3::new(0.0, 0.0, 5.0),
        center1: DVec3::new(0.0, 0.0, 5.0),
        radius: 1.0,
        texture: solid(0.5),
    };
    let ray = MotionRay {
        o: DVec3::ZERO,
        d: DVec3::Z,
        time: 0.0,
    };
    assert_eq!(s.intersect(&ray, 4.0), None);
    assert_eq!(s.intersect(&ray, 4.0 + 1e-12), Some(4.0));
    // From inside, the far root; from behind, nothing.
    let inside = MotionRay {
        o: DVec3::new(0.0, 0.0, 5.5),
        ..ray
    };
    assert!(close(
        s.intersect(&inside, f64::INFINITY).unwrap(),
        0.5,
        1e-14
    ));
    let behind = MotionRay {
        o: DVec3::new(0.0, 0.0, 7.0),
        ..ray
    };
    assert_eq!(s.intersect(&behind, f64::INFINITY), None);
    // A direction of length 2 halves the distance.
    let long = MotionRay {
        d: 2.0 * DVec3::Z,
        ..ray
    };
    assert!(close(
        s.intersect(&long, f64::INFINITY).unwrap(),
        2.0,
        1e-14
    ));
}

#[test]
fn small_far_sphere_does_not_cancel() {
    // Distance 1e8, radius 1: the textbook b² − c loses every digit here (b² = 1e16
    // leaves an ulp of 2), giving 1e8 or 1e8 − 1.41 instead of 1e8 − 1 (or 1e8 − 0.8
    // for the off-axis ray through x = 0.6).
    for (x, expect) in [(0.0, 1e8 - 1.0), (0.6, 1e8 - 0.8)] {
        let s = MovingSphere {
            center0: DVec3::new(x, 0.0, 1e8),
            center1: DVec3::new(x, 0.0, 1e8),
            radius: 1.0,
            texture: solid(0.5),
        };
        let ray = MotionRay {
            o: DVec3::ZERO,
            d: DVec3::Z,
            time: 0.3,
        };
        let d = s.intersect(&ray, f64::INFINITY).unwrap();
        assert!((d - expect).abs() < 1e-6, "x = {x}: {d} vs {expect}");
    }
}

#[test]
fn grazing_rays_are_finite() {
    // Exactly tangent: disc = 0, one hit at the tangent point.
    let s = MovingSphere {
        center0: DVec3::new(1.0, 0.0, 5.0),
        center1: DVec3::new(3.0, 0.0, 5.0),
        radius: 1.0,
        texture: solid(0.5),
    };
    let ray = MotionRay {
        o: DVec3::ZERO,
        d: DVec3::Z,
        time: 0.0,
    };
    assert_eq!(s.intersect(&ray, f64::INFINITY), Some(5.0));
    // Just outside: a miss, not NaN.
    let s2 = MovingSphere {
        center0: DVec3::new(1.0 + 1e-15, 0.0, 5.0),
        ..s
    };
    assert_eq!(s2.intersect(&ray, f64::INFINITY), None);
    // A ray from the tangent point along the tangent: the double root 0, no hit.
    let on = MotionRay {
        o: DVec3::new(0.0, 0.0, 5.0),
        ..ray
    };
    assert_eq!(s.intersect(&on, f64::INFINITY), None);
    // Through the camera: sweep u finely across a sphere's silhouette and the ground's
    // horizon, and across a light at the ground's own height (cos = 0): all finite.
    let scene = MotionScene::new(
        camera_z(),
        vec![MovingSphere {
            center0: DVec3::new(0.0, 0.0, 5.0),
            center1: DVec3::new(0.0, 0.0, 5.0),
            radius: 1.0,
            texture: solid(0.5),
        }],
        Some(Ground {
            height: -1.0,
            texture: solid(0.5),
        }),
        vec![
            PointLight {
                position: DVec3::new(0.0, 3.0, 0.0),
                intensity: [1.0; 3],
            },
            PointLight {
                position: DVec3::new(3.0, -1.0, 5.0),
                intensity: [1.0; 3],
            },
        ],
    )
    .unwrap();
    let mut lit = 0;
    for i in 0..=20_000 {
        let u = 32.0 + 8.0 * i as f64 / 20_000.0;
        for v in [24.0, 24.0 + 1e-9, 33.0] {
            let l = scene.radiance(u, v, 0.5);
            assert!(
                l.iter().all(|c| c.is_finite() && *c >= 0.0),
                "({u}, {v}): {l:?}"
            );
            lit += (l[0] > 0.0) as usize;
        }
    }
    assert!(lit > 1000, "the sweep saw the lit sphere only {lit} times");
}

#[test]
fn radiance_at_a_lit_point_matches_hand_value() {
    // Camera at (0, 2, −2) looking at the origin on the ground y = 0 (albedo 0.6);
    // light at (1, 2, 0): r² = 5, cos θ = 2 / √5, L = 0.6/π · I · (2/√5) / 5.
    let camera = MotionCamera::new(
        DVec3::new(0.0, 2.0, -2.0),
        DVec3::ZERO,
        DVec3::Y,
        50.0,
        40,
        30,
    )
    .unwrap();
    let ground = Some(Ground {
        height: 0.0,
        texture: solid(0.6),
    });
    let light = PointLight {
        position: DVec3::new(1.0, 2.0, 0.0),
        intensity: [3.0, 2.0, 1.0],
    };
    let scene = MotionScene::new(camera, vec![], ground, vec![light]).unwrap();
    let l = scene.radiance(20.0, 15.0, 0.7);
    for (c, (&got, &i)) in l.iter().zip(&light.intensity).enumerate() {
        let expect = 0.6 / PI * i * (2.0 / 5f64.sqrt()) / 5.0;
        assert!(close(got, expect, 1e-12), "channel {c}: {got} vs {expect}");
    }
    assert!(close(scene.luminance(20.0, 15.0, 0.7), luminance(l), 1e-15));
    // A second identical light doubles it; the hit counts 1 camera + 2 shadow rays.
    let two = MotionScene::new(camera, vec![], ground, vec![light, light]).unwrap();
    let (l2, rays) = two.radiance_and_rays(20.0, 15.0, 0.7);
    assert!(close(l2[1], 2.0 * l[1], 1e-14));
    assert_eq!(rays, 3);
}

#[test]
fn shadowed_point_is_black_and_shadows_move_at_time_t() {
    let camera = MotionCamera::new(
        DVec3::new(0.0, 2.0, -2.0),
        DVec3::ZERO,
        DVec3::Y,
        50.0,
        40,
        30,
    )
    .unwrap();
    let ground = Some(Ground {
        height: 0.0,
        texture: solid(0.6),
    });
    let light = PointLight {
        position: DVec3::new(1.0, 2.0, 0.0),
        intensity: [1.0; 3],
    };
    // An occluder on the segment from the origin to the light at t = 0, gone at t = 1.
    let occluder = MovingSphere {
        center0: DVec3::new(0.5, 1.0, 0.0),
        center1: DVec3::new(0.5, 1.0, 3.0),
        radius: 0.2,
        texture: solid(0.5),
    };
    let scene = MotionScene::new(camera, vec![occluder], ground, vec![light]).unwrap();
    assert_eq!(scene.radiance(20.0, 15.0, 0.0), [0.0; 3]);
    let free = scene.radiance(20.0, 15.0, 1.0);
    assert!(free.iter().all(|c| *c > 0.0), "{free:?}");
    // A light below the ground does not light its top side.
    let below = PointLight {
        position: DVec3::new(0.0, -1.0, 0.0),
        intensity: [1.0; 3],
    };
    let scene = MotionScene::new(camera, vec![], ground, vec![below]).unwrap();
    assert_eq!(scene.radiance(20.0, 15.0, 0.5), [0.0; 3]);
}

#[test]
fn outside_the_domain_is_zero_and_borders_are_finite() {
    let scene = MotionScene::default_scene(320, 240).unwrap();
    scene.validate().unwrap();
    for (u, v, t) in [
        (-1e-9, 100.0, 0.5),
        (320.0 + 1e-9, 100.0, 0.5),
        (100.0, -1e-9, 0.5),
        (100.0, 240.0 + 1e-9, 0.5),
        (100.0, 200.0, -1e-12),
        (100.0, 200.0, 1.0 + 1e-12),
        (f64::NAN, 200.0, 0.5),
        (100.0, f64::INFINITY, 0.5),
        (100.0, 200.0, f64::NAN),
    ] {
        assert_eq!(
            scene.radiance_and_rays(u, v, t),
            ([0.0; 3], 0),
            "{u} {v} {t}"
        );
    }
    // The ground fills the bottom row, so the borders there are lit and finite.
    let mut lit = 0;
    for u in [0.0, 160.0, 320.0] {
        for v in [0.0, 120.0, 240.0] {
            for t in [0.0, 1.0] {
                let l = scene.radiance(u, v, t);
                assert!(l.iter().all(|c| c.is_finite() && *c >= 0.0), "{u} {v} {t}");
                lit += (luminance(l) > 0.0) as usize;
            }
        }
    }
    assert!(lit >= 6, "only {lit} border points lit");
}

#[test]
fn default_scene_has_black_and_lit_regions_and_moves() {
    let scene = MotionScene::default_scene(320, 240).unwrap();
    let (mut black, mut total, mut changed) = (0, 0, 0);
    for j in 0..60 {
        for i in 0..80 {
            let (u, v) = (4.0 * i as f64 + 2.0, 4.0 * j as f64 + 2.0);
            let l0 = scene.radiance(u, v, 0.0);
            let l1 = scene.radiance(u, v, 1.0);
            total += 1;
            black += (luminance(l0) == 0.0) as usize;
            changed += (l0 != l1) as usize;
        }
    }
    let black = black as f64 / total as f64;
    assert!((0.1..0.6).contains(&black), "black fraction {black}");
    assert!(
        changed > total / 20,
        "only {changed} of {total} points change"
    );
    // Deterministic: the same point twice gives the same bits.
    assert_eq!(
        scene.radiance(123.4, 156.7, 0.37),
        scene.radiance(123.4, 156.7, 0.37)
    );
}

#[test]
fn scene_without_light_is_a_clear_error() {
    let scene = MotionScene::no_light(320, 240).unwrap();
    let e = scene.validate().unwrap_err();
    assert_eq!(
        e.message,
        "the scene has no light: every pixel is black, b = 0"
    );
    // Its radiance is zero, not NaN.
    for (u, v) in [(0.0, 0.0), (160.0, 200.0), (320.0, 240.0)] {
        assert_eq!(scene.radiance(u, v, 0.5), [0.0; 3]);
    }
    let dark = MotionScene::new(
        camera_z(),
        vec![],
        Some(Ground {
            height: -1.0,
            texture: solid(0.5),
        }),
        vec![PointLight {
            position: DVec3::Y,
            intensity: [0.0; 3],
        }],
    )
    .unwrap();
    assert!(
        dark.validate()
            .unwrap_err()
            .message
            .contains("zero intensity")
    );
}

#[test]
fn bad_descriptions_are_clear_errors() {
    let c = camera_z();
    let sphere = |r: f64, a: f64| MovingSphere {
        center0: DVec3::Z,
        center1: DVec3::Z,
        radius: r,
        texture: solid(a),
    };
    let e = MotionScene::new(c, vec![sphere(1.0, 0.5), sphere(-1.0, 0.5)], None, vec![]);
    assert!(e.unwrap_err().message.starts_with("sphere 1: the radius"));
    let e = MotionScene::new(c, vec![sphere(1.0, 1.5)], None, vec![]);
    assert!(e.unwrap_err().message.contains("albedo must be in [0, 1]"));
    let nan_light = PointLight {
        position: DVec3::new(f64::NAN, 0.0, 0.0),
        intensity: [1.0; 3],
    };
    let e = MotionScene::new(c, vec![], None, vec![nan_light]);
    assert!(e.unwrap_err().message.starts_with("light 0: the position"));
    assert!(MotionCamera::new(DVec3::ZERO, DVec3::ZERO, DVec3::Y, 60.0, 4, 3).is_err());
    assert!(MotionCamera::new(DVec3::ZERO, DVec3::Y, DVec3::Y, 60.0, 4, 3).is_err());
    assert!(MotionCamera::new(DVec3::ZERO, DVec3::Z, DVec3::Y, 180.0, 4, 3).is_err());
    assert!(MotionCamera::new(DVec3::ZERO, DVec3::Z, DVec3::Y, 60.0, 0, 3).is_err());
    assert!(MotionScene::default_scene(0, 240).is_err());
}

#[test]
fn checker_alternates() {
    let t = Texture::Checker {
        a: [1.0; 3],
        b: [0.0; 3],
        frequency: [2.0, 1.0],
    };
    assert_eq!(t.albedo([0.1, 0.1]), [1.0; 3]);
    assert_eq!(t.albedo([0.6, 0.1]), [0.0; 3]);
    assert_eq!(t.albedo([-0.1, 0.1]), [0.0; 3]);
    assert_eq!(t.albedo([0.6, 1.1]), [1.0; 3]);
}
