//! The bodies on the field as scene primitives, in the scene's one frame: a robot, the ball.
//! Both of the view's scenes (one role's, every agent's activity) draw them so.

use seeker_frames::{TRACK_UNTRACKED, TrackFrame};

use crate::foxglove::{Color, CylinderPrimitive, KeyValuePair, Pose, SceneEntity, Time, Vector3};

/// The scene's one coordinate frame: the field, metres, origin at its centre.
pub const FRAME_ID: &str = "field";

pub(crate) const ROBOT_DIAMETER_M: f64 = 0.18;
pub(crate) const ROBOT_HEIGHT_M: f64 = 0.15;
/// The league's ball (43 mm); the page draws it no smaller than a few pixels on any field.
const BALL_DIAMETER_M: f64 = 0.043;
const BALL: Color = Color::rgb(1.0, 1.0, 1.0);

/// A robot's body at (x, y), metres.
pub(crate) fn robot_cylinder(x: f64, y: f64, color: Color) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Pose::at(x, y, ROBOT_HEIGHT_M / 2.0),
        size: Vector3 {
            x: ROBOT_DIAMETER_M,
            y: ROBOT_DIAMETER_M,
            z: ROBOT_HEIGHT_M,
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    }
}

/// The ball, where the frame sees it.
pub(crate) fn ball_entity(track: &TrackFrame, t: Time, seq: u64) -> Option<SceneEntity> {
    if track.ball.status == TRACK_UNTRACKED {
        return None;
    }
    let (x, y) = (track.ball.x as f64 / 1e3, track.ball.y as f64 / 1e3);
    let mut entity = SceneEntity::new(t, FRAME_ID, "ball".to_string());
    entity.cylinders.push(CylinderPrimitive {
        pose: Pose::at(x, y, BALL_DIAMETER_M / 2.0),
        size: Vector3 {
            x: BALL_DIAMETER_M,
            y: BALL_DIAMETER_M,
            z: BALL_DIAMETER_M,
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: BALL,
    });
    entity.metadata.push(KeyValuePair {
        key: "seq".into(),
        value: seq.to_string(),
    });
    Some(entity)
}
