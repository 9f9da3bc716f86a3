//! The instance layout: which cameras an instance holds — their names, in the order of the
//! dataset's camera axis, and where each is mounted on the body — and which frames it keeps (tick
//! offsets from the merge start). The trial runner keeps these frames, the renderer places these
//! cameras, the dataset's shapes and the estimator's inputs follow from them; nothing else names a
//! camera or counts them.

/// Where a camera sits on the body and where it looks, in the body's frame (x ahead, y left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// Distance ahead of the body's centre, in units of the camera setup's mount offset
    /// (`CameraConfig::mount_offset_m`): 1 at the front, −1 at the back, 0 at the sides.
    pub ahead: f32,
    /// Distance (m) to the left of the centre line (negative: to the right).
    pub left_m: f32,
    /// The camera's heading relative to the body's (rad, counter-clockwise).
    pub look_rad: f32,
}

/// One onboard camera: its name (as datasets record it) and its mount.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The camera's name, e.g. `front`.
    pub name: &'static str,
    /// Where it sits and looks.
    pub mount: Mount,
}

/// The authors' four cameras, in the dataset's camera order: front and back on the centre line
/// at the mount offset, left and right 0.95 m to the sides, each looking away from the body.
pub const PAPER_CAMERAS: [Camera; 4] = [
    Camera {
        name: "front",
        mount: Mount {
            ahead: 1.0,
            left_m: 0.0,
            look_rad: 0.0,
        },
    },
    Camera {
        name: "back",
        mount: Mount {
            ahead: -1.0,
            left_m: 0.0,
            look_rad: std::f32::consts::PI,
        },
    },
    Camera {
        name: "left",
        mount: Mount {
            ahead: 0.0,
            left_m: 0.95,
            look_rad: std::f32::consts::FRAC_PI_2,
        },
    },
    Camera {
        name: "right",
        mount: Mount {
            ahead: 0.0,
            left_m: -0.95,
            look_rad: -std::f32::consts::FRAC_PI_2,
        },
    },
];

/// Tick offsets, relative to the merge start, of the frames an instance keeps: one second before
/// it, and the last three ticks up to it.
pub const PAPER_FRAME_OFFSETS: [i32; 4] = [-10, -2, -1, 0];

/// Images per instance of the paper's layout: frames × cameras.
pub const PAPER_VIEWS: usize = PAPER_CAMERAS.len() * PAPER_FRAME_OFFSETS.len();

/// The index of the paper's camera `name` in the camera order; a name that is not there fails to
/// compile where this is evaluated in a constant.
pub const fn paper_camera(name: &str) -> usize {
    let mut k = 0;
    while k < PAPER_CAMERAS.len() {
        if str_eq(PAPER_CAMERAS[k].name, name) {
            return k;
        }
        k += 1;
    }
    panic!("no such camera in PAPER_CAMERAS")
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The cameras and frames of an instance. Images of an instance are stored frame-major:
/// `[frames][cameras][H][W]`.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceLayout {
    cameras: Vec<Camera>,
    frame_offsets: Vec<i32>,
}

/// A layout that cannot hold instances.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayoutError {
    /// No camera, or no frame.
    #[error("an instance layout needs at least one camera and one frame")]
    Empty,
    /// Two cameras of one name.
    #[error("camera {0:?} appears twice in the layout")]
    DuplicateCamera(&'static str),
    /// Frame offsets out of order, repeated, or after the merge start.
    #[error("frame offsets {0:?} must rise strictly and end at or before the merge start (0)")]
    FrameOffsets(Vec<i32>),
}

impl Default for InstanceLayout {
    fn default() -> Self {
        Self::paper()
    }
}

impl InstanceLayout {
    /// The authors' layout: [`PAPER_CAMERAS`] at [`PAPER_FRAME_OFFSETS`].
    pub fn paper() -> Self {
        Self {
            cameras: PAPER_CAMERAS.to_vec(),
            frame_offsets: PAPER_FRAME_OFFSETS.to_vec(),
        }
    }

    /// A layout of `cameras` (in camera-axis order) at `frame_offsets`.
    pub fn new(cameras: Vec<Camera>, frame_offsets: Vec<i32>) -> Result<Self, LayoutError> {
        if cameras.is_empty() || frame_offsets.is_empty() {
            return Err(LayoutError::Empty);
        }
        for (k, c) in cameras.iter().enumerate() {
            if cameras[..k].iter().any(|d| d.name == c.name) {
                return Err(LayoutError::DuplicateCamera(c.name));
            }
        }
        let rising = frame_offsets.windows(2).all(|w| w[0] < w[1]);
        if !rising || frame_offsets.last().is_some_and(|&o| o > 0) {
            return Err(LayoutError::FrameOffsets(frame_offsets));
        }
        Ok(Self {
            cameras,
            frame_offsets,
        })
    }

    /// The cameras, in camera-axis order.
    pub fn cameras(&self) -> &[Camera] {
        &self.cameras
    }

    /// The cameras' names, in camera-axis order.
    pub fn camera_names(&self) -> Vec<String> {
        self.cameras.iter().map(|c| c.name.to_owned()).collect()
    }

    /// The kept frames' tick offsets from the merge start.
    pub fn frame_offsets(&self) -> &[i32] {
        &self.frame_offsets
    }

    /// Cameras per frame.
    pub fn camera_count(&self) -> usize {
        self.cameras.len()
    }

    /// Frames per instance.
    pub fn frame_count(&self) -> usize {
        self.frame_offsets.len()
    }

    /// Images per instance: frames × cameras.
    pub fn views(&self) -> usize {
        self.cameras.len() * self.frame_offsets.len()
    }

    /// The index of image (`frame`, `camera`) in an instance's frame-major order.
    pub fn view(&self, frame: usize, camera: usize) -> usize {
        frame * self.cameras.len() + camera
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_layout_is_four_cameras_at_four_frames() {
        let l = InstanceLayout::paper();
        assert_eq!(l.camera_names(), ["front", "back", "left", "right"]);
        assert_eq!(l.frame_offsets(), [-10, -2, -1, 0]);
        assert_eq!(l.views(), PAPER_VIEWS);
        assert_eq!(l.view(1, 2), 6);
        assert_eq!(paper_camera("right"), 3);
    }

    #[test]
    fn layouts_that_cannot_hold_instances_are_refused() {
        assert_eq!(
            InstanceLayout::new(vec![], vec![0]),
            Err(LayoutError::Empty)
        );
        let front = PAPER_CAMERAS[0];
        assert_eq!(
            InstanceLayout::new(vec![front, front], vec![0]),
            Err(LayoutError::DuplicateCamera("front"))
        );
        assert!(matches!(
            InstanceLayout::new(vec![front], vec![-1, -1]),
            Err(LayoutError::FrameOffsets(_))
        ));
        assert!(matches!(
            InstanceLayout::new(vec![front], vec![0, 2]),
            Err(LayoutError::FrameOffsets(_))
        ));
        assert!(InstanceLayout::new(vec![front], vec![-3, 0]).is_ok());
    }
}
