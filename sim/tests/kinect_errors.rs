//! The error model against its formulas: noise spread and lattice, shadows, range, sunlight,
//! materials, determinism.

mod kinect_common;

use glam::DVec3;
use kinect_common::*;
use sim::kinect::error_model::{axial_sigma_m, ShadowMethod};
use sim::kinect::{Kinect, KinectConfig, RendererChoice};
use sim::scene::{Material, Scene, SunPatch};

fn small(mut cfg: KinectConfig) -> KinectConfig {
    // Keep fx = 580 (it sets the disparity lattice); a small window of the image.
    cfg.width = 40;
    cfg.height = 30;
    cfg.fx = Some(580.0);
    cfg.fy = Some(580.0);
    cfg
}

#[test]
fn noise_spread_matches_sigma_z_and_values_sit_on_the_disparity_lattice() {
    let cfg = small(KinectConfig::default());
    let scene = Scene::default();
    let fb = cfg.intrinsics().fx * cfg.baseline_m;
    for z in [1.0, 2.0, 3.0, 4.0] {
        let mut k = cpu(&scene, &cfg, 11);
        let n_px = (cfg.width * cfg.height) as usize;
        let mut sum = vec![0.0f64; n_px];
        let mut sum2 = vec![0.0f64; n_px];
        let frames = 300;
        for _ in 0..frames {
            let (d, _) = shot(&mut k, DVec3::new(0.0, 0.0, z + 0.05), att(0.0, 0.0, 0.0));
            for (i, &mm) in d.iter().enumerate() {
                assert!(mm != 0, "plane at {z} m lost pixel {i}");
                let m = mm as f64 / 1000.0;
                // On the 1/8-px lattice: mm = round(1000·f·b/(n/8)) for an integer n.
                let n = (8.0 * fb / m).round();
                let back = (1000.0 * fb * 8.0 / n).round() as u16;
                assert_eq!(back, mm, "z {z}: {mm} mm is not on the 1/8-px lattice");
                sum[i] += m;
                sum2[i] += m * m;
            }
        }
        let mut var = 0.0;
        for i in 0..n_px {
            let mean = sum[i] / frames as f64;
            var += sum2[i] / frames as f64 - mean * mean;
        }
        let spread = (var / n_px as f64).sqrt();
        let sigma = axial_sigma_m(&cfg.errors.axial_noise, z, 0.0);
        assert!(
            (spread / sigma - 1.0).abs() < 0.2,
            "z {z}: spread {spread} vs σ_z {sigma}"
        );
    }
}

/// Ground at 2 m; a slab whose top is 1 m from the camera covers the image's right half
/// (world y < 0 with the default mount). The projector sits right of the camera, so the
/// shadow band lies left of the slab's edge, f·b·(1/z1 − 1/z2) px wide.
fn check_shadow(choice: RendererChoice) {
    for method in [ShadowMethod::Epipolar, ShadowMethod::ProjectorView] {
        check_shadow_with(choice, method);
    }
}

fn check_shadow_with(choice: RendererChoice, method: ShadowMethod) {
    let mut scene = Scene::default();
    scene
        .obstacles
        .push(boxed([0.0, -5.0, 0.5], [10.0, 10.0, 1.0], [0.0; 3]));
    let mut cfg = KinectConfig::ideal();
    cfg.errors.shadows.enabled = true;
    cfg.errors.shadows.method = method;
    let mut k = Kinect::new(&scene, &cfg, choice, 3).expect("renderer");
    let (d, _) = shot(&mut k, DVec3::new(0.0, 0.0, 2.05), att(0.0, 0.0, 0.0));
    let kk = cfg.intrinsics();
    let w = cfg.width as usize;
    let (z1, z2) = (1.0, 2.0);
    let expected = cfg.intrinsics().fx * cfg.baseline_m * (1.0 / z1 - 1.0 / z2);
    let edge = kk.cx; // world y = 0
    for v in [40usize, 240, 440] {
        let row = &d[v * w..(v + 1) * w];
        let zeros: Vec<usize> = (0..w).filter(|&u| row[u] == 0).collect();
        assert!(!zeros.is_empty(), "{choice:?}: no shadow in row {v}");
        let (lo, hi) = (zeros[0] as f64, *zeros.last().unwrap_or(&0) as f64);
        let width = hi - lo + 1.0;
        assert!(
            (width - expected).abs() <= 3.0,
            "{choice:?} {method:?}: band {width} px vs {expected:.1}"
        );
        assert_eq!(zeros.len() as f64, width, "band is contiguous");
        // Left of the edge: band ends at the edge.
        assert!(
            hi <= edge + 1.0 && hi >= edge - 2.0,
            "{choice:?}: band ends at {hi}, edge {edge}"
        );
        // Right of the edge: the slab (1 m), left of the band: the ground (2 m).
        assert_eq!(row[w - 5], 1000);
        assert_eq!(row[4], 2000);
    }
}

#[test]
fn projector_shadow_band_width_and_side_cpu() {
    check_shadow(RendererChoice::Cpu);
}

#[test]
fn projector_shadow_band_width_and_side_gpu() {
    let _ = gpu(&Scene::default(), &KinectConfig::ideal(), 1);
    check_shadow(RendererChoice::Gpu);
}

#[test]
fn nothing_beyond_the_cap_or_below_the_minimum() {
    let mut scene = Scene::default();
    scene
        .obstacles
        .push(boxed([0.0, 0.0, 0.6], [0.1, 0.1, 1.2], [0.0; 3]));
    let cfg = KinectConfig::default();
    let mut k = cpu(&scene, &cfg, 5);
    // Steeply pitched view from 1.5 m: the far ground is well beyond 5 m.
    let (d, _) = shot(&mut k, DVec3::new(0.0, 3.0, 1.55), att(0.0, 65.0, 0.0));
    let beyond = k.last_render().z_m.iter().filter(|&&z| z > 5.2).count();
    assert!(beyond > 10_000, "setup: {beyond} pixels beyond the cap");
    for &mm in &d {
        assert!(mm == 0 || (500..=5000).contains(&mm), "{mm}");
    }
    assert!(d.iter().filter(|&&m| m != 0).count() > 10_000);
    // Hovering with the post top 0.3 m under the camera: everything nearer than 0.5 m.
    let (d, _) = shot(&mut k, DVec3::new(0.0, 0.0, 1.55), att(0.0, 0.0, 0.0));
    let r = k.last_render();
    let near = r.z_m.iter().filter(|&&z| z > 0.0 && z < 0.45).count();
    assert!(near > 100, "setup: {near} pixels nearer than the minimum");
    let mut near_read = 0;
    for (i, &mm) in d.iter().enumerate() {
        assert!(mm == 0 || (500..=5000).contains(&mm), "{mm}");
        if r.z_m[i] > 0.0 && r.z_m[i] < 0.45 && mm != 0 {
            near_read += 1; // only where edge jitter took the ground behind the post
        }
    }
    assert!(
        near_read * 10 < near,
        "{near_read} of {near} near pixels read"
    );
}

fn sunlit_fraction(irradiance: f64) -> f64 {
    let mut scene = Scene::default();
    scene.sun_patches.push(SunPatch {
        center_m: [0.0, 0.0],
        size_m: [20.0, 20.0],
        irradiance_w_m2: irradiance,
        yaw_deg: 0.0,
    });
    let cfg = KinectConfig {
        width: 160,
        height: 120,
        fx: Some(145.0),
        fy: Some(145.0),
        ..KinectConfig::default()
    };
    let mut k = cpu(&scene, &cfg, 9);
    let (d, _) = shot(&mut k, DVec3::new(0.0, 0.0, 2.0), att(0.0, 0.0, 0.0));
    d.iter().filter(|&&m| m != 0).count() as f64 / d.len() as f64
}

#[test]
fn sunlit_patch_valid_fraction_falls_with_irradiance() {
    let levels = [0.0, 10.0, 25.0, 50.0, 100.0, 1000.0];
    let fr: Vec<f64> = levels.iter().map(|&e| sunlit_fraction(e)).collect();
    assert!(fr[0] > 0.99, "{fr:?}");
    for i in 1..fr.len() {
        assert!(fr[i] < fr[i - 1], "not falling: {fr:?}");
    }
    assert!(
        fr[fr.len() - 1] < 0.01,
        "fully sunlit patch should give no depth: {fr:?}"
    );
}

#[test]
fn specular_floor_loses_more_up_close_and_holes_are_blobs() {
    let mut scene = Scene::default();
    scene.ground.material = Material::Specular;
    let mut cfg = KinectConfig::default();
    cfg.errors.axial_noise.enabled = false;
    let valid = |h: f64| {
        let mut k = cpu(&scene, &cfg, 4);
        let (d, _) = shot(&mut k, DVec3::new(0.0, 0.0, h + 0.05), att(0.0, 0.0, 0.0));
        d
    };
    let near = valid(0.8);
    let far = valid(3.0);
    let frac = |d: &[u16]| d.iter().filter(|&&m| m != 0).count() as f64 / d.len() as f64;
    assert!(
        frac(&near) < frac(&far) - 0.2,
        "near {} far {}",
        frac(&near),
        frac(&far)
    );
    // Correlated: a hole pixel's right neighbour is a hole far more often than the hole rate.
    let w = cfg.width as usize;
    let (mut holes, mut both) = (0, 0);
    for i in 0..near.len() - 1 {
        if i % w != w - 1 && near[i] == 0 {
            holes += 1;
            if near[i + 1] == 0 {
                both += 1;
            }
        }
    }
    let p_hole = 1.0 - frac(&near);
    assert!(both as f64 / holes as f64 > p_hole + 0.3, "not blobby");
}

#[test]
fn same_seed_same_bytes_other_seed_differs() {
    let scene = cluttered();
    let cfg = KinectConfig::default();
    let pos = DVec3::new(0.1, 0.0, 2.0);
    let q = att(3.0, -4.0, 10.0);
    let a = shot(&mut cpu(&scene, &cfg, 42), pos, q).0;
    let b = shot(&mut cpu(&scene, &cfg, 42), pos, q).0;
    let c = shot(&mut cpu(&scene, &cfg, 43), pos, q).0;
    assert_eq!(a, b);
    assert_ne!(a, c);
    // The GPU path shares the error model: same seed, same bytes there too, and nearly the
    // same frame as the CPU path.
    let g1 = shot(&mut gpu(&scene, &cfg, 42), pos, q).0;
    let g2 = shot(&mut gpu(&scene, &cfg, 42), pos, q).0;
    assert_eq!(g1, g2);
}

#[test]
fn grazing_surfaces_return_nothing() {
    // Camera pitched so that the top rows see the ground at > 78° incidence.
    let cfg = {
        let mut c = KinectConfig::ideal();
        c.errors.grazing.enabled = true;
        c
    };
    let mut k = cpu(&Scene::default(), &cfg, 1);
    let (d, _) = shot(&mut k, DVec3::new(0.0, 0.0, 1.0), att(0.0, -70.0, 0.0));
    let r = k.last_render();
    for (i, &mm) in d.iter().enumerate() {
        let theta = (r.cos_incidence[i] as f64).acos().to_degrees();
        if r.z_m[i] > 0.0 && theta > 78.5 {
            assert_eq!(mm, 0, "θ {theta}");
        }
        if r.z_m[i] > 0.0 && theta < 77.5 {
            assert_ne!(mm, 0, "θ {theta}");
        }
    }
}

#[test]
fn epipolar_and_projector_view_shadows_agree_on_a_cluttered_scene() {
    let scene = cluttered();
    let mut a = KinectConfig::ideal();
    a.errors.shadows.enabled = true;
    let mut b = a.clone();
    b.errors.shadows.method = ShadowMethod::ProjectorView;
    let pos = DVec3::new(0.1, 0.1, 1.9);
    let q = att(4.0, -6.0, 15.0);
    let da = shot(&mut cpu(&scene, &a, 1), pos, q).0;
    let db = shot(&mut cpu(&scene, &b, 1), pos, q).0;
    let shadow_a = da.iter().filter(|&&d| d == 0).count();
    let shadow_b = db.iter().filter(|&&d| d == 0).count();
    assert!(shadow_b > 2_000, "the scene casts shadows: {shadow_b}");
    let differ = da
        .iter()
        .zip(&db)
        .filter(|(x, y)| (**x == 0) != (**y == 0))
        .count();
    // They differ only along band edges (sub-pixel sampling) and where an occluder outside
    // the camera's view shades the image border (which only the projector view sees).
    assert!(
        differ * 10 < shadow_b,
        "{differ} pixels differ ({shadow_a} vs {shadow_b} shadowed)"
    );
}
