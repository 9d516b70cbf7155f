//! Shared helpers of the Kinect integration tests.
#![allow(dead_code)]

use glam::{DQuat, DVec3};
use sim::kinect::{Kinect, KinectConfig, RendererChoice};
use sim::scene::{Material, Obstacle, Scene, Shape};

/// The GPU renderer, or a test failure that says how to get an adapter.
pub fn gpu(scene: &Scene, cfg: &KinectConfig, seed: u64) -> Kinect {
    match Kinect::new(scene, cfg, RendererChoice::Gpu, seed) {
        Ok(k) => k,
        Err(e) => panic!(
            "no usable wgpu adapter ({e}); install Vulkan lavapipe: apt-get install -y mesa-vulkan-drivers libvulkan1"
        ),
    }
}

/// The CPU renderer.
pub fn cpu(scene: &Scene, cfg: &KinectConfig, seed: u64) -> Kinect {
    Kinect::new(scene, cfg, RendererChoice::Cpu, seed).expect("cpu kinect")
}

/// Vehicle attitude from roll, pitch, yaw in degrees (ZYX).
pub fn att(roll: f64, pitch: f64, yaw: f64) -> DQuat {
    DQuat::from_euler(
        glam::EulerRot::ZYX,
        yaw.to_radians(),
        pitch.to_radians(),
        roll.to_radians(),
    )
}

/// One frame right now: depth and ids.
pub fn shot(k: &mut Kinect, pos: DVec3, q: DQuat) -> (Vec<u16>, Vec<u16>) {
    let (f, l) = k.capture_now(pos, q, 0.0);
    (f.depth_mm.clone(), l.to_vec())
}

/// A box obstacle.
pub fn boxed(center: [f64; 3], size: [f64; 3], rpy: [f64; 3]) -> Obstacle {
    Obstacle {
        name: None,
        material: Material::Diffuse,
        shape: Shape::Box {
            center_m: center,
            size_m: size,
            rpy_deg: rpy,
        },
    }
}

/// A scene with one of every primitive kind and a pit.
pub fn cluttered() -> Scene {
    let mut s = Scene::default();
    s.obstacles
        .push(boxed([0.4, 0.3, 0.3], [0.5, 0.4, 0.6], [0.0, 0.0, 20.0]));
    s.obstacles.push(Obstacle {
        name: None,
        material: Material::Diffuse,
        shape: Shape::Cylinder {
            center_m: [-0.5, 0.4, 0.4],
            radius_m: 0.2,
            length_m: 0.8,
            rpy_deg: [0.0; 3],
        },
    });
    s.obstacles.push(Obstacle {
        name: None,
        material: Material::Diffuse,
        shape: Shape::Cone {
            center_m: [0.3, -0.6, 0.35],
            radius_m: 0.3,
            height_m: 0.7,
            rpy_deg: [0.0; 3],
        },
    });
    s.obstacles.push(Obstacle {
        name: None,
        material: Material::Diffuse,
        shape: Shape::Ramp {
            center_m: [-0.6, -0.5, 0.2],
            size_m: [0.8, 0.5, 0.4],
            rpy_deg: [0.0, 0.0, -30.0],
        },
    });
    s.obstacles.push(Obstacle {
        name: None,
        material: Material::Diffuse,
        shape: Shape::Cylinder {
            center_m: [0.0, 0.0, 0.15],
            radius_m: 0.1,
            length_m: 1.2,
            rpy_deg: [0.0, 90.0, 45.0],
        },
    });
    // A tetrahedron mesh.
    s.obstacles.push(Obstacle {
        name: None,
        material: Material::Diffuse,
        shape: Shape::Mesh {
            center_m: [0.9, -0.2, 0.0],
            vertices_m: vec![
                [0.0, 0.0, 0.5],
                [0.25, 0.0, 0.0],
                [-0.15, 0.2, 0.0],
                [-0.15, -0.2, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
            rpy_deg: [0.0; 3],
        },
    });
    s.pits.push(sim::scene::Pit {
        name: None,
        center_m: [-0.9, 0.9],
        size_m: [0.6, 0.5],
        depth_m: 0.4,
        yaw_deg: 10.0,
    });
    s
}

/// How two renders of one view agree.
pub struct Agreement {
    /// Pixels in the image.
    pub pixels: usize,
    /// Pixels with a reading in both.
    pub valid_in_both: usize,
    /// Of those, the pixels whose readings differ by at most 2 mm.
    pub within_2mm: usize,
    /// Pixels with the same object id in both.
    pub ids_equal: usize,
}

impl Agreement {
    /// Compares two (depth, ids) shots of the same view.
    pub fn of(a: &(Vec<u16>, Vec<u16>), b: &(Vec<u16>, Vec<u16>)) -> Self {
        let ((da, ia), (db, ib)) = (a, b);
        let both: Vec<usize> = (0..da.len())
            .filter(|&i| da[i] != 0 && db[i] != 0)
            .collect();
        Agreement {
            pixels: da.len(),
            valid_in_both: both.len(),
            within_2mm: both
                .iter()
                .filter(|&&i| (da[i] as i32 - db[i] as i32).abs() <= 2)
                .count(),
            ids_equal: (0..da.len()).filter(|&i| ia[i] == ib[i]).count(),
        }
    }

    /// Fraction of the pixels valid in both that agree within 2 mm.
    pub fn depth_fraction(&self) -> f64 {
        self.within_2mm as f64 / self.valid_in_both as f64
    }

    /// Fraction of all pixels with equal ids.
    pub fn id_fraction(&self) -> f64 {
        self.ids_equal as f64 / self.pixels as f64
    }

    /// Asserts that at least `fraction` of the pixels agree, in depth (of those valid in
    /// both) and in id (of all).
    pub fn assert_at_least(&self, fraction: f64) {
        assert!(
            self.depth_fraction() >= fraction,
            "depth agreement {} < {fraction}",
            self.depth_fraction()
        );
        assert!(
            self.id_fraction() >= fraction,
            "id agreement {} < {fraction}",
            self.id_fraction()
        );
    }
}
