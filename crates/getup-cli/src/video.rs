//! Frames to files: the status bar and text overlay of a frame, GIF (always) and MP4 (through
//! ffmpeg when installed) videos, and a strip of snapshots side by side as one PNG.

use anyhow::{Context, Result, bail};
use getup_sim::render::Frame;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `text` into the frame's lower left corner (embedded DejaVu Sans via plotters).
pub(crate) fn overlay_text(f: &mut Frame, text: &str) -> Result<()> {
    use plotters::prelude::*;
    crate::plot::register_font();
    let (w, h) = (f.width as u32, f.height as u32);
    let size = (h / 18).max(12);
    let root = BitMapBackend::with_buffer(&mut f.rgb, (w, h)).into_drawing_area();
    let style = ("sans-serif", size).into_font().color(&WHITE);
    let shadow = ("sans-serif", size).into_font().color(&BLACK);
    let y = (h - size - 6) as i32;
    root.draw(&Text::new(text.to_string(), (9, y + 1), shadow))
        .map_err(|e| anyhow::anyhow!("overlay: {e}"))?;
    root.draw(&Text::new(text.to_string(), (8, y), style))
        .map_err(|e| anyhow::anyhow!("overlay: {e}"))?;
    root.present()
        .map_err(|e| anyhow::anyhow!("overlay: {e}"))?;
    Ok(())
}

/// A thin bar along the top: green while the success criterion holds, grey otherwise.
pub(crate) fn mark_status(f: &mut Frame, success: bool) {
    let color = if success {
        [40, 170, 60]
    } else {
        [150, 150, 150]
    };
    for y in 0..(f.height / 60).max(3) {
        for x in 0..f.width {
            let i = 3 * (y * f.width + x);
            f.rgb[i..i + 3].copy_from_slice(&color);
        }
    }
}

pub(crate) fn which(cmd: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join(cmd))
            .find(|c| c.is_file())
    })
}

pub fn write_gif(path: &Path, frames: &[Frame], fps: f64) -> Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let (w, h) = (frames[0].width as u16, frames[0].height as u16);
    let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), w, h, &[])?;
    enc.set_repeat(gif::Repeat::Infinite)?;
    let delay = (100.0 / fps).round() as u16;
    for f in frames {
        let mut frame = gif::Frame::from_rgb_speed(w, h, &f.rgb, 20);
        frame.delay = delay;
        enc.write_frame(&frame)?;
    }
    Ok(())
}

pub(crate) fn write_mp4(path: &Path, frames: &[Frame], fps: f64) -> Result<()> {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut child = std::process::Command::new("ffmpeg")
        .args([
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
        ])
        .args([
            "-s",
            &format!("{w}x{h}"),
            "-r",
            &format!("{fps}"),
            "-i",
            "-",
        ])
        .args(["-pix_fmt", "yuv420p", "-vcodec", "libx264"])
        .arg(path)
        .stdin(std::process::Stdio::piped())
        .spawn()
        .context("starting ffmpeg")?;
    {
        let stdin = child.stdin.as_mut().context("ffmpeg stdin")?;
        for f in frames {
            stdin.write_all(&f.rgb)?;
        }
    }
    let status = child.wait()?;
    if !status.success() {
        bail!("ffmpeg failed writing {}", path.display());
    }
    Ok(())
}

/// `n` frames evenly spaced over the episode, side by side in one PNG.
pub fn write_strip(path: &Path, frames: &[Frame], n: usize) -> Result<()> {
    let n = n.clamp(1, frames.len());
    let (w, h) = (frames[0].width, frames[0].height);
    let picks: Vec<&Frame> = (0..n)
        .map(|i| &frames[i * (frames.len() - 1) / (n - 1).max(1)])
        .collect();
    let mut rgb = vec![255u8; 3 * w * n * h];
    for (k, f) in picks.iter().enumerate() {
        for y in 0..h {
            let dst = 3 * (y * w * n + k * w);
            rgb[dst..dst + 3 * w].copy_from_slice(&f.rgb[3 * y * w..3 * (y + 1) * w]);
        }
    }
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), (w * n) as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header()?.write_image_data(&rgb)?;
    Ok(())
}
