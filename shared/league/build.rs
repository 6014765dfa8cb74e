//! Compiles the league's `.proto` files (in `proto/`, as the league publishes them) into prost
//! types, with protox: a pure-Rust protobuf compiler, so building needs no `protoc`.

use std::path::PathBuf;

/// ssl-vision's, the trackers' and the game controller's messages (`RoboCup-SSL/ssl-go-tools`).
const PROTOS: [&str; 3] = [
    "vision/ssl_vision_wrapper.proto",
    "tracked/ssl_vision_wrapper_tracked.proto",
    "gc/ssl_gc_referee_message.proto",
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto");
    let descriptors = protox::compile(PROTOS, ["proto"])?;
    prost_build::Config::new().compile_fds(descriptors)?;

    // The legacy wrapper (a log's type-2 records) numbers its geometry differently; its
    // detection frame is the one above, so it refers to that type rather than making another.
    let legacy_out = PathBuf::from(std::env::var("OUT_DIR")?).join("legacy");
    std::fs::create_dir_all(&legacy_out)?;
    let legacy = protox::compile(
        ["messages_robocup_ssl_wrapper_legacy.proto"],
        ["proto/ssl-vision"],
    )?;
    prost_build::Config::new()
        .out_dir(&legacy_out)
        .extern_path(
            ".SSL_DetectionFrame",
            "crate::messages::proto::SslDetectionFrame",
        )
        .extern_path(
            ".SSL_GeometryCameraCalibration",
            "crate::messages::proto::SslGeometryCameraCalibration",
        )
        .compile_fds(legacy)?;
    Ok(())
}
