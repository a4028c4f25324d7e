//! A ray-cast depth camera (the 3-D sensor beside the 2-D LIDAR): a pinhole grid of rays from a
//! mount on the robot, pitched down, with seeded Gaussian range noise. Its points, in the map
//! frame, go through the 3-D voxel pipeline (`mpc_runtime::cloud`). Allocation-free after
//! construction.

use crate::lidar::Rng;
use crate::world::World;

/// Camera parameters (the defaults: a head camera like TIAGo's or Fetch's, 1.1 m up above the
/// base centre and 0.1 m forward, pitched 35° down, 58° x 45°, 64 x 48 rays, 6 m range, 5 mm
/// noise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraConfig {
    /// Mount position in the base frame (x forward, y left, z up from the floor), m.
    pub mount: [f64; 3],
    /// Pitch below the horizontal (rad, positive looks down).
    pub pitch: f64,
    /// Horizontal field of view (rad).
    pub hfov: f64,
    /// Vertical field of view (rad).
    pub vfov: f64,
    /// Rays per row.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Largest range (m); farther hits return no point.
    pub range_max: f64,
    /// Standard deviation of the Gaussian range noise (m); 0 for none.
    pub noise_std: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            mount: [0.1, 0.0, 1.1],
            pitch: 35f64.to_radians(),
            hfov: 58f64.to_radians(),
            vfov: 45f64.to_radians(),
            cols: 64,
            rows: 48,
            range_max: 6.0,
            noise_std: 0.005,
        }
    }
}

/// The camera: configuration, noise source and point buffer.
#[derive(Debug, Clone)]
pub struct DepthCamera {
    config: CameraConfig,
    rng: Rng,
    points: Vec<[f64; 3]>,
    len: usize,
}

impl DepthCamera {
    /// A camera with noise seeded by `seed`.
    pub fn new(config: CameraConfig, seed: u64) -> Self {
        let n = config.cols.max(1) * config.rows.max(1);
        DepthCamera { config, rng: Rng::new(seed), points: vec![[0.0; 3]; n], len: 0 }
    }

    /// The configuration.
    pub fn config(&self) -> &CameraConfig {
        &self.config
    }

    /// Rays per frame (the largest number of points a frame returns).
    pub fn rays(&self) -> usize {
        self.points.len()
    }

    /// The unit direction of ray `(row, col)` in the map frame for a base heading `theta`, and
    /// the camera's origin for the base at `(x, y)`.
    fn ray(&self, x: f64, y: f64, theta: f64, row: usize, col: usize) -> ([f64; 3], [f64; 3]) {
        let c = &self.config;
        let frac = |i: usize, n: usize| if n > 1 { i as f64 / (n - 1) as f64 - 0.5 } else { 0.0 };
        // Pinhole: a grid on the image plane at unit depth.
        let (u, v) =
            ((0.5 * c.hfov).tan() * 2.0 * frac(col, c.cols), (0.5 * c.vfov).tan() * 2.0 * frac(row, c.rows));
        // Camera frame (x forward, y left, z up): the ray (1, -u, -v), pitched down about y.
        let n = (1.0 + u * u + v * v).sqrt();
        let (fx, fy, fz) = (1.0 / n, -u / n, -v / n);
        let (sp, cp) = c.pitch.sin_cos();
        let (bx, bz) = (cp * fx + sp * fz, -sp * fx + cp * fz);
        let (st, ct) = theta.sin_cos();
        let d = [ct * bx - st * fy, st * bx + ct * fy, bz];
        let m = c.mount;
        let o = [x + ct * m[0] - st * m[1], y + st * m[0] + ct * m[1], m[2]];
        (o, d)
    }

    /// One frame of `world` from a camera at `origin` (map frame) whose axes (x forward, y
    /// left, z up: the columns of the row-major `rot`) are those of a sensor frame placed
    /// anywhere on the robot; the configuration's `mount` and `pitch` are not used (they are in
    /// the pose). The same points as [`DepthCamera::capture`] for
    /// `origin = base + Rz(theta) mount` and `rot = Rz(theta) Ry(pitch)`.
    pub fn capture_from(&mut self, world: &World, origin: [f64; 3], rot: &[f64; 9]) -> &[[f64; 3]] {
        let c = self.config;
        let (rows, cols) = (c.rows.max(1), c.cols.max(1));
        let frac = |i: usize, n: usize| if n > 1 { i as f64 / (n - 1) as f64 - 0.5 } else { 0.0 };
        self.len = 0;
        for row in 0..rows {
            for col in 0..cols {
                let (u, v) = (
                    (0.5 * c.hfov).tan() * 2.0 * frac(col, c.cols),
                    (0.5 * c.vfov).tan() * 2.0 * frac(row, c.rows),
                );
                let n = (1.0 + u * u + v * v).sqrt();
                let f = [1.0 / n, -u / n, -v / n];
                let d = [
                    rot[0] * f[0] + rot[1] * f[1] + rot[2] * f[2],
                    rot[3] * f[0] + rot[4] * f[1] + rot[5] * f[2],
                    rot[6] * f[0] + rot[7] * f[1] + rot[8] * f[2],
                ];
                let Some(t) = world.ray_cast3(origin, d) else { continue };
                if t > c.range_max {
                    continue;
                }
                let t = if c.noise_std > 0.0 { t + c.noise_std * self.rng.gaussian() } else { t };
                self.points[self.len] = [origin[0] + t * d[0], origin[1] + t * d[1], origin[2] + t * d[2]];
                self.len += 1;
            }
        }
        &self.points[..self.len]
    }

    /// One frame of `world` from the base pose `(x, y, theta)`: the map-frame points of the rays
    /// that hit a box or a wall within range (the floor returns nothing, see
    /// [`World::ray_cast3`]), in row-major ray order.
    pub fn capture(&mut self, world: &World, x: f64, y: f64, theta: f64) -> &[[f64; 3]] {
        let (rows, cols) = (self.config.rows.max(1), self.config.cols.max(1));
        self.len = 0;
        for row in 0..rows {
            for col in 0..cols {
                let (o, d) = self.ray(x, y, theta, row, col);
                let Some(t) = world.ray_cast3(o, d) else { continue };
                if t > self.config.range_max {
                    continue;
                }
                let t = if self.config.noise_std > 0.0 {
                    t + self.config.noise_std * self.rng.gaussian()
                } else {
                    t
                };
                self.points[self.len] = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
                self.len += 1;
            }
        }
        &self.points[..self.len]
    }
}
