//! The obstacles the camera has shown: remembered while they may still be there.

use super::{CameraFrame, MAX_REMEMBERED};
use crate::camera::View;
use crate::cost::Obstacle;
use crate::reflex;

/// The camera's obstacles, remembered across ticks so the cost and the guard keep avoiding
/// one after it leaves the footprint.
///
/// A sighting beyond [`MAX_REMEMBERED`] forgets the oldest (counted in
/// [`ObstacleMemory::forgotten`]). An obstacle is forgotten too when the footprint covers it
/// whole while the camera no longer reports it: it is gone (smoke clears), and its penalty
/// would otherwise stay for the mission. A camera dropout reports nothing and says nothing.
#[derive(Clone, Debug)]
pub(super) struct ObstacleMemory {
    remembered: heapless::Vec<Obstacle, MAX_REMEMBERED>,
    /// An obstacle overlapped the last frame's footprint.
    in_view: bool,
    /// Obstacles dropped for a newer sighting, since the start.
    forgotten: u32,
}

impl ObstacleMemory {
    /// Nothing remembered.
    pub(super) const fn new() -> Self {
        Self { remembered: heapless::Vec::new(), in_view: false, forgotten: 0 }
    }

    /// Takes in one tick's camera frame seen from `view`; `fences` are known already and are
    /// not remembered twice. Returns whether an obstacle came into view this tick: the
    /// reflex's trigger.
    pub(super) fn observe(
        &mut self,
        view: &View,
        camera: Option<CameraFrame<'_>>,
        fences: &[Obstacle],
    ) -> bool {
        let Some(frame) = camera else { return false };
        for ob in frame.obstacles {
            if reflex::overlaps(view, ob) && !self.remembered.contains(ob) && !fences.contains(ob) {
                self.remember(*ob);
            }
        }
        self.remembered
            .retain(|ob| frame.obstacles.contains(ob) || !ob.vertices().iter().all(|v| view.contains(*v)));
        let in_view = frame.obstacles.iter().any(|ob| reflex::overlaps(view, ob));
        let came_into_view = in_view && !self.in_view;
        self.in_view = in_view;
        came_into_view
    }

    /// The obstacles remembered, oldest first.
    pub(super) fn remembered(&self) -> &[Obstacle] {
        &self.remembered
    }

    /// Obstacles dropped for a newer sighting since the start.
    pub(super) const fn forgotten(&self) -> u32 {
        self.forgotten
    }

    fn remember(&mut self, ob: Obstacle) {
        if self.remembered.is_full() {
            self.remembered.remove(0);
            self.forgotten = self.forgotten.saturating_add(1);
        }
        let pushed = self.remembered.push(ob);
        debug_assert!(pushed.is_ok(), "a slot was freed above");
    }
}
