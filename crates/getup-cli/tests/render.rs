//! Rendering: frames show the robot, videos have the frame count their length asks for.
#![cfg(feature = "render")]

mod common;
use common::getup;

fn gif_frames(path: &std::path::Path) -> Vec<Vec<u8>> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let mut frames = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        frames.push(f.buffer.to_vec());
    }
    frames
}

/// A small render of A1 holding its standing posture, `seconds` long at `fps`, into `out`.
fn render_standing_a1(
    seconds: &str,
    fps: &str,
    out: &std::path::Path,
    extra: &[&str],
) -> std::process::Output {
    let mut args = vec![
        "render",
        "--robot",
        "a1",
        "--init",
        "posture:standing",
        "--seconds",
        seconds,
        "--fps",
        fps,
        "--width",
        "160",
        "--height",
        "120",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    getup(&args)
}

#[test]
fn video_has_expected_frames_and_shows_the_robot() {
    let dir = std::env::temp_dir().join(format!("getup-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gif = dir.join("stand.gif");
    let strip = dir.join("strip.png");
    let out = render_standing_a1(
        "2",
        "12.5",
        &gif,
        &["--strip", strip.to_str().unwrap(), "--strip-frames", "4"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 2 s at 12.5 fps: 25 frames plus the first one.
    let frames = gif_frames(&gif);
    assert_eq!(frames.len(), 26);
    // Not blank: many distinct colours.
    let mut colours: Vec<&[u8]> = frames[5].chunks(4).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 20, "{} colours", colours.len());
    let info = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&strip).unwrap(),
    ))
    .read_info()
    .unwrap();
    assert_eq!((info.info().width, info.info().height), (640, 120));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_render_requests_give_clear_errors() {
    let out = getup(&["render", "--robot", "a1", "--out", "/tmp/x.avi"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains(".gif"));
    let out = getup(&[
        "render",
        "--policy",
        "/nonexistent/policy",
        "--out",
        "/tmp/x.gif",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("/nonexistent/policy"),
        "{err}"
    );
    let out = getup(&[
        "render",
        "--robot",
        "a1",
        "--init",
        "posture:standing",
        "--seconds",
        "0.1",
        "--out",
        "/nonexistent-dir/x.gif",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("/nonexistent-dir/x.gif"),
        "{err}"
    );
}

#[test]
fn postures_picture_has_one_panel_per_key_posture() {
    let path = std::env::temp_dir().join(format!("getup-postures-{}.png", std::process::id()));
    let out = getup(&[
        "postures",
        "--robot",
        "a1",
        "--out",
        path.to_str().unwrap(),
        "--width",
        "80",
        "--height",
        "60",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()))
        .read_info()
        .unwrap();
    assert_eq!((info.info().width, info.info().height), (6 * 80, 60));
    std::fs::remove_file(path).ok();
}

/// MP4 goes through ffmpeg: with it on PATH the video has the frames its length asks for (counted
/// by ffprobe); without it the error says what to install.
#[test]
fn mp4_has_expected_frames_or_names_ffmpeg() {
    let dir = std::env::temp_dir().join(format!("getup-render-mp4-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mp4 = dir.join("stand.mp4");
    let out = render_standing_a1("1", "5", &mp4, &[]);
    let has_ffmpeg = std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_ffmpeg {
        assert!(!out.status.success());
        assert!(String::from_utf8_lossy(&out.stderr).contains("ffmpeg"));
        return;
    }
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let probe = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
        .arg(&mp4)
        .output()
        .expect("ffprobe comes with ffmpeg");
    let frames = String::from_utf8_lossy(&probe.stdout).trim().to_string();
    // 1 s at 5 fps: 5 frames plus the first one.
    assert_eq!(frames, "6", "ffprobe: {frames}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_policy_for_another_robot_is_refused_by_name() {
    let policy =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/a1-ksi/policy");
    let out_file = std::env::temp_dir().join(format!("getup-other-{}.gif", std::process::id()));
    let out = getup(&[
        "render",
        "--policy",
        policy.to_str().unwrap(),
        "--robot",
        "b1",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("policy is for robot `a1`, not `b1`"), "{err}");
    assert!(!out_file.exists(), "nothing written");
}
