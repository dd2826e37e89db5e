//! The square path of the square-tracing experiment (thesis §7.1, Fig. 7.2).

use crate::closed_loop::TaskPath;

/// The square path of §7.1 (counter-clockwise from the lower-left corner).
#[derive(Debug, Clone)]
pub(crate) struct SquarePath {
    pub(crate) corner: [f64; 2],
    pub(crate) side: f64,
    pub(crate) period: f64,
    pub(crate) cycles: usize,
}

impl TaskPath for SquarePath {
    fn at(&self, t: f64, pos: &mut [f64], vel: &mut [f64]) {
        if t >= self.period * self.cycles as f64 || t < 0.0 {
            pos.copy_from_slice(&self.corner);
            vel.fill(0.0);
            return;
        }
        let u = (t / self.period).fract() * 4.0;
        let edge = (u.floor() as usize).min(3);
        let s = u - edge as f64;
        let speed = 4.0 * self.side / self.period;
        let (start, dir): ([f64; 2], [f64; 2]) = match edge {
            0 => ([0.0, 0.0], [1.0, 0.0]),
            1 => ([1.0, 0.0], [0.0, 1.0]),
            2 => ([1.0, 1.0], [-1.0, 0.0]),
            _ => ([0.0, 1.0], [0.0, -1.0]),
        };
        for i in 0..2 {
            pos[i] = self.corner[i] + self.side * (start[i] + s * dir[i]);
            vel[i] = speed * dir[i];
        }
    }
}
