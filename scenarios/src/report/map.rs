//! `map.png`: the companion's terrain map at the end of a run — known ground, obstacles and
//! unknown cells, the landing disc it chose, the track it estimated and the touchdown.

use detector::map::{CellClass, TerrainMap};
use std::path::Path;

/// Known ground.
const GROUND_RGB: [u8; 3] = [196, 222, 190];
/// Obstacle (or a surface off the ground level).
const OBSTACLE_RGB: [u8; 3] = [200, 40, 40];
/// Unknown.
const UNKNOWN_RGB: [u8; 3] = [70, 70, 70];
/// The landing disc's outline.
const DISC_RGB: [u8; 3] = [30, 90, 230];
/// The estimated track.
const TRACK_RGB: [u8; 3] = [0, 0, 0];
/// The touchdown.
const TOUCHDOWN_RGB: [u8; 3] = [250, 200, 0];
/// Pixels per cell edge.
const SCALE: usize = 3;

/// What the picture shows, copied out of the companion at the end of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct MapPicture {
    /// Cells along x and y.
    pub cells: [usize; 2],
    /// Cell edge, m.
    pub cell_m: f64,
    /// World [x, y] of the corner of cell (0, 0).
    pub origin_m: [f64; 2],
    /// Cell classes, row-major from y = 0 (south).
    pub classes: Vec<CellClass>,
    /// The chosen landing disc: centre and radius, m.
    pub disc: Option<([f64; 2], f64)>,
    /// The estimated track, world [x, y].
    pub track: Vec<[f64; 2]>,
    /// The touchdown, world [x, y].
    pub touchdown: Option<[f64; 2]>,
}

impl MapPicture {
    /// Copies the classes out of `map`.
    pub fn from_map(
        map: &TerrainMap,
        disc: Option<([f64; 2], f64)>,
        track: &[[f64; 2]],
        touchdown: Option<[f64; 2]>,
    ) -> MapPicture {
        let (nx, ny) = map.dims();
        let c = map.cell_center(0, 0);
        let cell_m = map.config().cell_m;
        MapPicture {
            cells: [nx, ny],
            cell_m,
            origin_m: [c[0] - 0.5 * cell_m, c[1] - 0.5 * cell_m],
            classes: (0..ny)
                .flat_map(|iy| (0..nx).map(move |ix| (ix, iy)))
                .map(|(ix, iy)| map.class(ix, iy))
                .collect(),
            disc,
            track: track.to_vec(),
            touchdown,
        }
    }

    /// The RGB image: width, height and pixels (north up).
    pub fn render(&self) -> (usize, usize, Vec<u8>) {
        let [nx, ny] = self.cells;
        let (w, h) = (nx * SCALE, ny * SCALE);
        let mut img = vec![0u8; w * h * 3];
        for iy in 0..ny {
            for ix in 0..nx {
                let rgb = match self.classes[iy * nx + ix] {
                    CellClass::Ground => GROUND_RGB,
                    CellClass::Obstacle => OBSTACLE_RGB,
                    CellClass::Unknown => UNKNOWN_RGB,
                };
                for dy in 0..SCALE {
                    let row = h - 1 - (iy * SCALE + dy);
                    for dx in 0..SCALE {
                        let i = (row * w + ix * SCALE + dx) * 3;
                        img[i..i + 3].copy_from_slice(&rgb);
                    }
                }
            }
        }
        let px = |p: [f64; 2]| -> Option<(usize, usize)> {
            let fx = (p[0] - self.origin_m[0]) / self.cell_m * SCALE as f64;
            let fy = (p[1] - self.origin_m[1]) / self.cell_m * SCALE as f64;
            (fx >= 0.0 && fy >= 0.0 && (fx as usize) < w && (fy as usize) < h)
                .then(|| (fx as usize, h - 1 - fy as usize))
        };
        let mut dot = |p: [f64; 2], rgb: [u8; 3], r: i64| {
            if let Some((u, v)) = px(p) {
                for dv in -r..=r {
                    for du in -r..=r {
                        let (uu, vv) = (u as i64 + du, v as i64 + dv);
                        if uu >= 0 && vv >= 0 && (uu as usize) < w && (vv as usize) < h {
                            let i = (vv as usize * w + uu as usize) * 3;
                            img[i..i + 3].copy_from_slice(&rgb);
                        }
                    }
                }
            }
        };
        for p in &self.track {
            dot(*p, TRACK_RGB, 0);
        }
        if let Some((c, r)) = self.disc {
            for k in 0..360 {
                let a = f64::from(k).to_radians();
                dot([c[0] + r * a.cos(), c[1] + r * a.sin()], DISC_RGB, 0);
            }
            dot(c, DISC_RGB, 1);
        }
        if let Some(t) = self.touchdown {
            dot(t, TOUCHDOWN_RGB, 2);
        }
        (w, h, img)
    }
}

/// Writes `picture` to `path` as an RGB PNG (atomically).
pub fn write_map_png(path: &Path, picture: &MapPicture) -> Result<(), String> {
    let (w, h, img) = picture.render();
    super::artifacts::write_png(
        path,
        w as u32,
        h as u32,
        landsim_files::png::PngKind::Rgb8,
        &img,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_picture_colours_cells_and_marks_the_disc_and_touchdown() {
        let p = MapPicture {
            cells: [4, 2],
            cell_m: 1.0,
            origin_m: [0.0, 0.0],
            classes: vec![
                CellClass::Ground,
                CellClass::Obstacle,
                CellClass::Unknown,
                CellClass::Ground,
                CellClass::Ground,
                CellClass::Ground,
                CellClass::Ground,
                CellClass::Ground,
            ],
            disc: None,
            track: vec![],
            touchdown: Some([3.5, 1.5]),
        };
        let (w, h, img) = p.render();
        assert_eq!((w, h), (12, 6));
        let at = |u: usize, v: usize| {
            [
                img[(v * w + u) * 3],
                img[(v * w + u) * 3 + 1],
                img[(v * w + u) * 3 + 2],
            ]
        };
        // Cell (1, 0) is in the bottom row of the picture (north up).
        assert_eq!(at(4, 5), OBSTACLE_RGB);
        assert_eq!(at(7, 5), UNKNOWN_RGB);
        assert_eq!(at(0, 0), GROUND_RGB);
        assert_eq!(at(10, 1), TOUCHDOWN_RGB);
    }
}
