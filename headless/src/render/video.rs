//! H.264 in MP4, in-process: RGBA frames → I420 (openh264's converter) → openh264 (its
//! bundled source, built with cc) → length-prefixed samples muxed by the `mp4` crate. The
//! file is written under a temporary name and renamed when complete.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use openh264::encoder::{
    BitRate, Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, RateControlMode,
};
use openh264::formats::{RgbaSliceU8, YUVBuffer};
use openh264::OpenH264API;

use super::RenderError;

fn failed(what: &str, e: impl std::fmt::Display) -> RenderError {
    RenderError::Failed(format!("{what}: {e}"))
}

/// Target bit rate for a frame size and rate: about 0.12 bit per pixel.
pub fn bitrate_bps(width: u32, height: u32, fps: u32) -> u32 {
    let bps = 0.12 * f64::from(width) * f64::from(height) * f64::from(fps);
    bps.clamp(200_000.0, 40_000_000.0) as u32
}

/// Splits an Annex-B NAL (with its start code) into its payload.
fn strip_start_code(nal: &[u8]) -> &[u8] {
    if nal.starts_with(&[0, 0, 0, 1]) {
        &nal[4..]
    } else if nal.starts_with(&[0, 0, 1]) {
        &nal[3..]
    } else {
        nal
    }
}

/// An H.264 encoder writing one MP4 file.
pub struct Mp4Encoder {
    encoder: Encoder,
    yuv: YUVBuffer,
    writer: Option<mp4::Mp4Writer<BufWriter<File>>>,
    tmp: PathBuf,
    path: PathBuf,
    width: u32,
    height: u32,
    fps: u32,
    frames: u64,
    sample: Vec<u8>,
}

impl Mp4Encoder {
    /// Opens `path` (through `path.partial`) for `width`×`height` frames (both even) at
    /// `fps` frames per second.
    pub fn create(path: &Path, width: u32, height: u32, fps: u32) -> Result<Self, RenderError> {
        if !width.is_multiple_of(2) || !height.is_multiple_of(2) {
            return Err(RenderError::BadInput(format!(
                "--width/--height {width}×{height}: H.264 (4:2:0) needs even sizes"
            )));
        }
        let tmp = path.with_extension("mp4.partial");
        let file = File::create(&tmp).map_err(|e| {
            RenderError::BadInput(format!(
                "{}: cannot write the video: {e}; choose a writable --out",
                path.display()
            ))
        })?;
        let config = EncoderConfig::new()
            .bitrate(BitRate::from_bps(bitrate_bps(width, height, fps)))
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .rate_control_mode(RateControlMode::Bufferbased)
            .skip_frames(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(2 * fps))
            .num_threads(1);
        let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)
            .map_err(|e| failed("cannot start the H.264 encoder", e))?;
        let mp4_config = mp4::Mp4Config {
            major_brand: str::parse("isom").map_err(|e| failed("mp4", e))?,
            minor_version: 512,
            compatible_brands: vec![
                str::parse("isom").map_err(|e| failed("mp4", e))?,
                str::parse("iso2").map_err(|e| failed("mp4", e))?,
                str::parse("avc1").map_err(|e| failed("mp4", e))?,
                str::parse("mp41").map_err(|e| failed("mp4", e))?,
            ],
            timescale: 1000,
        };
        let writer = mp4::Mp4Writer::write_start(BufWriter::new(file), &mp4_config)
            .map_err(|e| failed("cannot start the MP4 file", e))?;
        Ok(Self {
            encoder,
            yuv: YUVBuffer::new(width as usize, height as usize),
            writer: Some(writer),
            tmp,
            path: path.to_path_buf(),
            width,
            height,
            fps,
            frames: 0,
            sample: Vec::new(),
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Converts one RGBA frame (top row first) to I420.
    pub fn convert(&mut self, rgba: &[u8]) {
        self.yuv.read_rgba8(RgbaSliceU8::new(
            rgba,
            (self.width as usize, self.height as usize),
        ));
    }

    /// Encodes the frame last converted and muxes it.
    pub fn encode_converted(&mut self) -> Result<(), RenderError> {
        let bits = self
            .encoder
            .encode(&self.yuv)
            .map_err(|e| failed("H.264 encoding failed", e))?;
        let is_sync = matches!(bits.frame_type(), FrameType::IDR);
        if matches!(bits.frame_type(), FrameType::Skip | FrameType::Invalid) {
            return Err(RenderError::Failed(format!(
                "the H.264 encoder skipped frame {}",
                self.frames
            )));
        }
        self.sample.clear();
        let mut sps = None;
        let mut pps = None;
        for l in 0..bits.num_layers() {
            let Some(layer) = bits.layer(l) else { continue };
            for n in 0..layer.nal_count() {
                let Some(nal) = layer.nal_unit(n) else {
                    continue;
                };
                let nal = strip_start_code(nal);
                match nal.first().map(|b| b & 0x1f) {
                    Some(7) => sps = Some(nal.to_vec()),
                    Some(8) => pps = Some(nal.to_vec()),
                    Some(_) => {
                        self.sample
                            .extend_from_slice(&(nal.len() as u32).to_be_bytes());
                        self.sample.extend_from_slice(nal);
                    }
                    None => {}
                }
            }
        }
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| RenderError::Failed("the MP4 file is closed".into()))?;
        if self.frames == 0 {
            let (Some(sps), Some(pps)) = (sps, pps) else {
                return Err(RenderError::Failed(
                    "the H.264 encoder gave no parameter sets with its first frame".into(),
                ));
            };
            writer
                .add_track(&mp4::TrackConfig {
                    track_type: mp4::TrackType::Video,
                    timescale: self.fps * 1000,
                    language: "und".into(),
                    media_conf: mp4::MediaConfig::AvcConfig(mp4::AvcConfig {
                        width: self.width as u16,
                        height: self.height as u16,
                        seq_param_set: sps,
                        pic_param_set: pps,
                    }),
                })
                .map_err(|e| failed("cannot add the video track", e))?;
        }
        writer
            .write_sample(
                1,
                &mp4::Mp4Sample {
                    start_time: self.frames * 1000,
                    duration: 1000,
                    rendering_offset: 0,
                    is_sync,
                    bytes: bytes::Bytes::copy_from_slice(&self.sample),
                },
            )
            .map_err(|e| failed(&format!("{}: cannot write", self.path.display()), e))?;
        self.frames += 1;
        Ok(())
    }

    /// Converts, encodes and muxes one RGBA frame.
    pub fn push(&mut self, rgba: &[u8]) -> Result<(), RenderError> {
        self.convert(rgba);
        self.encode_converted()
    }

    /// Finishes the file and renames it into place.
    pub fn finish(mut self) -> Result<PathBuf, RenderError> {
        let mut writer = self
            .writer
            .take()
            .ok_or_else(|| RenderError::Failed("the MP4 file is closed".into()))?;
        if self.frames == 0 {
            let _ = std::fs::remove_file(&self.tmp);
            return Err(RenderError::BadInput(
                "no frames to encode: --from/--to select no instant of the run".into(),
            ));
        }
        writer
            .write_end()
            .map_err(|e| failed(&format!("{}: cannot finish", self.path.display()), e))?;
        let buf = writer.into_writer();
        let file = buf
            .into_inner()
            .map_err(|e| failed(&format!("{}: cannot write", self.path.display()), e))?;
        file.sync_all()
            .map_err(|e| failed(&format!("{}: cannot write", self.path.display()), e))?;
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| failed(&format!("{}: cannot rename", self.path.display()), e))?;
        Ok(self.path.clone())
    }
}

impl Drop for Mp4Encoder {
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes an RGBA frame as PNG.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), RenderError> {
    let bad = |e: &dyn std::fmt::Display| {
        RenderError::BadInput(format!("{}: cannot write the frame: {e}", path.display()))
    };
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header().map_err(|e| bad(&e))?;
        w.write_image_data(rgba).map_err(|e| bad(&e))?;
        w.finish().map_err(|e| bad(&e))?;
    }
    // Whole or absent, as every output (`crate::outputs::write_atomic`, without the
    // flush to disk a frame each would cost).
    crate::outputs::write_atomic_unsynced(path, &bytes).map_err(|e| bad(&e))
}

/// Reads a PNG as RGBA (for golden-image comparisons).
pub fn read_png(path: &Path) -> Result<(u32, u32, Vec<u8>), RenderError> {
    let bad = |e: &dyn std::fmt::Display| {
        RenderError::BadInput(format!("{}: cannot read the image: {e}", path.display()))
    };
    let file = File::open(path).map_err(|e| bad(&e))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
    let mut reader = dec.read_info().map_err(|e| bad(&e))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| bad(&"image too large"))?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(|e| bad(&e))?;
    buf.truncate(info.buffer_size());
    if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
        return Err(bad(&"expected 8-bit RGBA"));
    }
    Ok((info.width, info.height, buf))
}
