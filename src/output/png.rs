//! PNG encoding: 8-bit RGB images and palette images, written atomically.

use super::{OutputError, write_bytes};
use std::path::Path;

/// Encode an 8-bit RGB image (`rgb.len() == 3 * width * height`) as PNG bytes.
pub fn encode_png_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, String> {
    if rgb.len() != 3 * width as usize * height as usize {
        return Err(format!(
            "RGB buffer of {} bytes for a {width} x {height} image",
            rgb.len()
        ));
    }
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Heat maps and thumbnails (up to 2^18 pixels; one per case on every gate run): speed over
    // size. Anti-aliased plots compress 3-5x better at the balanced level and are few.
    enc.set_compression(if width as u64 * height as u64 <= 1 << 18 {
        png::Compression::Fastest
    } else {
        png::Compression::Balanced
    });
    let mut writer = enc.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// Encode an 8-bit RGB image (`rgb.len() == 3 * width * height`) as PNG and write it atomically
/// (see [`super::write_atomic`]).
pub fn write_png_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), OutputError> {
    let bytes = encode_png_rgb(width, height, rgb).map_err(|msg| OutputError::Png {
        path: path.to_path_buf(),
        msg,
    })?;
    write_bytes(path, &bytes)
}

/// Encode an 8-bit palette image (`px.len() == width * height`, every index below
/// `palette.len() <= 256`) as PNG and write it atomically (see [`super::write_atomic`]). Adaptive row
/// filters with fdeflate's fastest mode: on the heat maps (rows repeat, cells span runs of
/// pixels) this is 10x smaller than unfiltered and about as fast.
pub fn write_png_indexed(
    path: &Path,
    width: u32,
    height: u32,
    palette: &[[u8; 3]],
    px: &[u8],
) -> Result<(), OutputError> {
    let png_err = |msg: String| OutputError::Png {
        path: path.to_path_buf(),
        msg,
    };
    if px.len() != width as usize * height as usize || palette.is_empty() || palette.len() > 256 {
        return Err(png_err(format!(
            "{} indices and {} colours for a {width} x {height} palette image",
            px.len(),
            palette.len()
        )));
    }
    // The largest index first (a fold vectorises; `find` runs byte by byte), then the culprit.
    if px.iter().fold(0u8, |a, &b| a.max(b)) as usize >= palette.len()
        && let Some(&i) = px.iter().find(|&&i| i as usize >= palette.len())
    {
        return Err(png_err(format!(
            "index {i} outside a palette of {} colours",
            palette.len()
        )));
    }
    let mut out = Vec::with_capacity(px.len() / 8);
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(palette.concat());
        enc.set_compression(png::Compression::Fastest);
        enc.set_filter(png::Filter::Adaptive);
        let mut writer = enc.write_header().map_err(|e| png_err(e.to_string()))?;
        writer
            .write_image_data(px)
            .map_err(|e| png_err(e.to_string()))?;
        writer.finish().map_err(|e| png_err(e.to_string()))?;
    }
    write_bytes(path, &out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mcverify-png-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn palette_png_round_trips_and_rejects_bad_indices() {
        let d = scratch("palette");
        let palette = [[255, 255, 255], [10, 20, 30], [200, 0, 0]];
        let px: Vec<u8> = (0..6 * 4).map(|i| (i % 3) as u8).collect();
        let p = d.join("p.png");
        write_png_indexed(&p, 6, 4, &palette, &px).unwrap();
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&p).unwrap()));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (6, 4));
        assert_eq!(info.color_type, png::ColorType::Indexed);
        assert_eq!(&buf[..info.buffer_size()], &px[..]);
        assert_eq!(r.info().palette.as_deref().unwrap(), &palette.concat()[..]);
        // An index past the palette, or a buffer of the wrong size, is an error naming the file.
        let e = write_png_indexed(&d.join("q.png"), 6, 4, &palette[..2], &px).unwrap_err();
        assert!(e.to_string().contains("q.png"), "{e}");
        assert!(write_png_indexed(&d.join("q.png"), 5, 4, &palette, &px).is_err());
        assert!(!d.join("q.png").exists());
    }
}
