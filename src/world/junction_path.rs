//! A vehicle's path through a junction, as right of way reads it: the lanes of its path that lie in
//! the junction, where each starts, and the view the decide phase keeps of each vehicle's junction
//! (`World::junction_views`), apart from the rules in `junction` so that the world's state can hold
//! the views without the rules.

use smallvec::SmallVec;

use crate::map::{JunctionIdx, LaneIdx};

/// A lane of a vehicle's path through a junction and where it starts: the arc length (m) from the
/// vehicle's centre to the lane's start along the path (negative once the vehicle is on it).
pub(super) type PathLane = (LaneIdx, f32);

/// A vehicle's path through a junction: a few lanes, kept off the heap (right of way asks for
/// several per vehicle and substep).
pub(super) type JunctionPath = SmallVec<[PathLane; 4]>;

/// A vehicle's path through a junction, looked up (`World::junction_views`) or computed.
pub(super) enum PathRef<'a> {
    Cached(&'a [PathLane]),
    Fresh(JunctionPath),
}

impl std::ops::Deref for PathRef<'_> {
    type Target = [PathLane];

    fn deref(&self) -> &[PathLane] {
        match self {
            PathRef::Cached(path) => path,
            PathRef::Fresh(path) => path,
        }
    }
}

/// A vehicle's junction as right of way sees it: the junction it is in (`line` `None`), or the one
/// it approaches and the distance (m) from its centre to that junction's line; and its path there.
#[derive(Clone, Debug)]
pub(super) struct JunctionView {
    pub(super) junction: JunctionIdx,
    pub(super) line: Option<f32>,
    pub(super) path: JunctionPath,
}
