//! A ray-cast 2-D LIDAR with optional seeded Gaussian range noise.

use mpc_runtime::perception::Scan;

use crate::world::World;

/// LIDAR parameters (the defaults: 270°, 0.33°, 25 m, 1 cm noise, 0.25 m above the floor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarConfig {
    /// Field of view (rad), centred on the robot's heading.
    pub fov: f64,
    /// Angle between beams (rad).
    pub increment: f64,
    /// Smallest valid range (m).
    pub range_min: f64,
    /// Largest range (m); beams that hit nothing closer return `+inf`.
    pub range_max: f64,
    /// Standard deviation of the Gaussian range noise (m); 0 for none.
    pub noise_std: f64,
    /// Height of the scan plane above the floor (m): the LIDAR sees the boxes that cross it
    /// (a shelf board at arm height is invisible to it, the reason for a 3-D sensor).
    pub height: f64,
}

impl Default for LidarConfig {
    fn default() -> Self {
        LidarConfig {
            fov: 270f64.to_radians(),
            increment: 0.33f64.to_radians(),
            range_min: 0.05,
            range_max: 25.0,
            noise_std: 0.01,
            height: 0.25,
        }
    }
}

/// A seeded random source (splitmix64 with Box-Muller Gaussians), so runs are reproducible.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `(0, 1]`.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal.
    pub fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// The LIDAR: configuration, noise source and range buffer.
#[derive(Debug, Clone)]
pub struct Lidar {
    config: LidarConfig,
    rng: Rng,
    ranges: Vec<f64>,
}

impl Lidar {
    /// A LIDAR with noise seeded by `seed`.
    pub fn new(config: LidarConfig, seed: u64) -> Self {
        let beams = (config.fov / config.increment).floor() as usize + 1;
        Lidar { config, rng: Rng::new(seed), ranges: vec![0.0; beams] }
    }

    /// Number of beams.
    pub fn beams(&self) -> usize {
        self.ranges.len()
    }

    /// Scans `world` from the pose `(x, y, theta)` (sensor at the base centre).
    pub fn scan(&mut self, world: &World, x: f64, y: f64, theta: f64) -> Scan<'_> {
        let c = self.config;
        let angle_min = -0.5 * c.fov;
        for (i, r) in self.ranges.iter_mut().enumerate() {
            let a = angle_min + i as f64 * c.increment;
            *r = match world.ray_cast_at(x, y, theta + a, Some(c.height)) {
                Some(d) if d <= c.range_max => {
                    if c.noise_std > 0.0 {
                        d + c.noise_std * self.rng.gaussian()
                    } else {
                        d
                    }
                }
                _ => f64::INFINITY,
            };
        }
        Scan {
            ranges: &self.ranges,
            angle_min,
            angle_increment: c.increment,
            range_min: c.range_min,
            range_max: c.range_max,
        }
    }
}

/// The points of `scan`'s finite ranges in the map frame, for a sensor at `pose` (`[x, y, yaw]`)
/// and `height`.
pub fn scan_points(scan: &Scan<'_>, pose: [f64; 3], height: f64) -> Vec<[f64; 3]> {
    scan.ranges
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_finite())
        .map(|(i, r)| {
            let a = pose[2] + scan.angle_min + i as f64 * scan.angle_increment;
            [pose[0] + r * a.cos(), pose[1] + r * a.sin(), height]
        })
        .collect()
}
