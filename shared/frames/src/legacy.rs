//! Older layouts a recording may still hold, and their reading into today's frames: nothing a
//! user recorded stops reading when a frame grows.

use bytemuck::{Pod, Zeroable};

use crate::{
    CameraDetections, Detection, GroundTruth, Header, MAX_CAMERAS, MAX_DETECTIONS, StageStamps,
    VisionFrame,
};

/// `seeker.CameraDetections.v2`: robots only.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CameraDetectionsV2 {
    pub t_capture: f64,
    pub t_sent: f64,
    pub camera_id: u32,
    pub frame_number: u32,
    pub num_robots: u32,
    pub _reserved: u32,
    pub robots: [Detection; MAX_DETECTIONS],
}

/// `seeker.VisionFrame.v3`: its cameras saw no ball.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct VisionFrameV3 {
    pub header: Header,
    pub t_frame: f64,
    pub num_cameras: u32,
    pub _reserved: u32,
    pub truth: GroundTruth,
    pub cameras: [CameraDetectionsV2; MAX_CAMERAS],
    pub stamps: StageStamps,
}

/// The reader of an older [`VisionFrame`] layout, if it is one this build knows.
pub(crate) fn vision_frame_of(
    type_name: &str,
    layout_version: u32,
    size: usize,
) -> Option<fn(&[u8]) -> VisionFrame> {
    (type_name == "seeker.VisionFrame.v3"
        && layout_version == 3
        && size == std::mem::size_of::<VisionFrameV3>())
    .then_some(vision_frame_from_v3)
}

fn vision_frame_from_v3(bytes: &[u8]) -> VisionFrame {
    let old: VisionFrameV3 = bytemuck::pod_read_unaligned(bytes);
    let mut frame = VisionFrame::zeroed();
    frame.header = old.header;
    frame.t_frame = old.t_frame;
    frame.num_cameras = old.num_cameras;
    frame.truth = old.truth;
    frame.stamps = old.stamps;
    for (new, old) in frame.cameras.iter_mut().zip(&old.cameras) {
        *new = CameraDetections {
            t_capture: old.t_capture,
            t_sent: old.t_sent,
            camera_id: old.camera_id,
            frame_number: old.frame_number,
            num_robots: old.num_robots,
            num_balls: 0,
            robots: old.robots,
            balls: Zeroable::zeroed(),
        };
    }
    frame
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Frame;

    #[test]
    fn a_version_3_vision_frame_reads_as_today_s_with_no_balls() {
        let mut old = VisionFrameV3::zeroed();
        old.header = Header::new(7, 1_000, 2);
        old.t_frame = 0.5;
        old.num_cameras = 2;
        old.cameras[1].camera_id = 1;
        old.cameras[1].num_robots = 1;
        old.cameras[1].t_capture = 0.49;
        old.cameras[1].robots[0] = Detection {
            confidence: 0.9,
            x: 10.0,
            y: -20.0,
            orientation: 0.3,
            robot_id: 2,
            team: 1,
            _reserved: [0; 2],
        };
        let read = VisionFrame::older_layout(
            "seeker.VisionFrame.v3",
            3,
            std::mem::size_of::<VisionFrameV3>(),
        )
        .expect("version 3 is known");
        let frame = read(bytemuck::bytes_of(&old));
        assert!(frame.validate().is_ok());
        assert_eq!(frame.header, old.header);
        assert_eq!(frame.cameras().len(), 2);
        assert_eq!(frame.cameras()[1].robots(), &old.cameras[1].robots[..1]);
        assert!(frame.cameras().iter().all(|c| c.balls().is_empty()));
        // Another size, version or name is not this layout.
        assert!(VisionFrame::older_layout("seeker.VisionFrame.v3", 3, 100).is_none());
        assert!(VisionFrame::older_layout("seeker.VisionFrame.v2", 2, 0).is_none());
    }
}
