//! What the map advances with: a zone's [`Frame`], the [`Forecast`] trait, and
//! [`Persistence`], the forecast that moves nothing.

use crate::geometry::Vec2;
use crate::math;

/// Where a group of fire points is: the centre and size of its zone. Fire spread depends on
/// the direction of the front more than on where it is, so the predictor reads a point in its
/// zone's frame: zones of different sizes under the same wind then look alike to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Mean position of the zone's points (the zone centre of §2.4), m.
    pub centre: Vec2,
    /// Root-mean-square distance of its points from the centre, at least [`Frame::MIN_RADIUS_M`], m.
    pub radius_m: f32,
}

impl Frame {
    /// Smallest radius a frame reports, m: a zone of one point still has a frame.
    pub const MIN_RADIUS_M: f32 = 1.0;

    /// The frame of `positions` (the frame at the origin for none), through [`FrameSum`].
    pub fn of(positions: impl Iterator<Item = Vec2>) -> Self {
        let mut sum = FrameSum::default();
        for p in positions {
            sum.add(p);
        }
        sum.frame()
    }

    /// A position as the network reads it: relative to the centre, in radii.
    #[inline]
    pub fn input(&self, p: Vec2) -> [f32; 2] {
        let u = (p - self.centre) * (1.0 / self.radius_m);
        [u.x, u.y]
    }
}

/// A [`Frame`] being summed one point at a time (so that work on it can be sliced). Sums run
/// from the first point, so kilometre coordinates lose no precision.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameSum {
    origin: Vec2,
    sum: Vec2,
    sum_sq: f32,
    count: u32,
}

impl FrameSum {
    /// No points.
    pub const ZERO: Self = Self { origin: Vec2::ZERO, sum: Vec2::ZERO, sum_sq: 0.0, count: 0 };

    /// Adds a point.
    pub fn add(&mut self, p: Vec2) {
        if self.count == 0 {
            self.origin = p;
        }
        let d = p - self.origin;
        self.sum = self.sum + d;
        self.sum_sq += d.norm_sq();
        self.count += 1;
    }

    /// The frame of the points added.
    pub fn frame(&self) -> Frame {
        if self.count == 0 {
            return Frame { centre: Vec2::ZERO, radius_m: Frame::MIN_RADIUS_M };
        }
        let k = 1.0 / self.count as f32;
        let mean = self.sum * k;
        let variance = (self.sum_sq * k - mean.norm_sq()).max(0.0);
        Frame { centre: self.origin + mean, radius_m: math::sqrt(variance).max(Frame::MIN_RADIUS_M) }
    }
}

/// Predicts where a fire point will be one span later: the network, or a baseline.
pub trait Forecast {
    /// The span the forecast covers, s.
    fn span_s(&self) -> f32;

    /// Where the fire point at `p`, of the zone `frame`, will be one span later.
    fn forecast(&self, frame: &Frame, p: Vec2) -> Vec2;

    /// [`Forecast::forecast`] in place for several points of one zone (override to batch).
    fn forecast_batch(&self, frame: &Frame, points: &mut [Vec2]) {
        for p in points {
            *p = self.forecast(frame, *p);
        }
    }
}

/// The persistence baseline: the fire does not move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Persistence {
    /// The span, s.
    pub span_s: f32,
}

impl Forecast for Persistence {
    fn span_s(&self) -> f32 {
        self.span_s
    }

    fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
        p
    }
}
