//! PNG files for [`Image`]: the one PNG reader and writer of the renderer, the app and
//! their tests.

use std::path::Path;

use crate::{Image, RenderError};

impl Image {
    /// Writes the image as an 8-bit RGBA PNG, atomically: to a temporary file beside
    /// `path` that is renamed into place, so a failed write never leaves half a file where
    /// an older picture was.
    ///
    /// ```
    /// let path = std::env::temp_dir().join("stick-solo-doc-save.png");
    /// let image = render::Image { width: 2, height: 1, rgba: vec![255, 0, 0, 255, 0, 0, 255, 255] };
    /// image.save_png(&path)?;
    /// assert_eq!(render::Image::load_png(&path)?, image);
    /// # Ok::<(), render::RenderError>(())
    /// ```
    ///
    /// # Errors
    /// [`RenderError::ImageFile`] naming the file, if it cannot be written or the image's
    /// pixels do not match its size.
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        let fail = |e: &dyn std::fmt::Display| RenderError::ImageFile {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let expected = u64::from(self.width) * u64::from(self.height) * 4;
        if self.rgba.len() as u64 != expected {
            let size = format!("{}x{}", self.width, self.height);
            let got = self.rgba.len();
            return Err(fail(&format!("{got} bytes of pixels for a {size} image")));
        }
        let tmp = path.with_extension("png.partial");
        let written = (|| {
            let file = std::fs::File::create(&tmp).map_err(|e| fail(&e))?;
            let writer = std::io::BufWriter::new(file);
            let mut encoder = png::Encoder::new(writer, self.width, self.height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            let mut w = encoder.write_header().map_err(|e| fail(&e))?;
            w.write_image_data(&self.rgba).map_err(|e| fail(&e))?;
            w.finish().map_err(|e| fail(&e))
        })();
        if let Err(e) = written {
            // The temporary file is ours and half written; the error above is the one
            // worth reporting, whether or not this removal succeeds.
            std::fs::remove_file(&tmp).ok();
            return Err(e);
        }
        std::fs::rename(&tmp, path).map_err(|e| fail(&e))
    }

    /// Reads a PNG as 8-bit RGBA: grey, grey and alpha, RGB, palette and 16-bit images are
    /// converted.
    ///
    /// # Errors
    /// [`RenderError::ImageFile`] naming the file, if it cannot be read or is not a PNG.
    pub fn load_png(path: &Path) -> Result<Self, RenderError> {
        let fail = |e: &dyn std::fmt::Display| RenderError::ImageFile {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let file = std::fs::File::open(path).map_err(|e| fail(&e))?;
        let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
        decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = decoder.read_info().map_err(|e| fail(&e))?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| fail(&"too large to read"))?;
        let mut buf = vec![0; size];
        let info = reader.next_frame(&mut buf).map_err(|e| fail(&e))?;
        buf.truncate(info.buffer_size());
        let rgba = match info.color_type {
            png::ColorType::Rgba => buf,
            png::ColorType::Rgb => buf
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect(),
            png::ColorType::GrayscaleAlpha => buf
                .chunks_exact(2)
                .flat_map(|p| [p[0], p[0], p[0], p[1]])
                .collect(),
            png::ColorType::Grayscale => buf.iter().flat_map(|&g| [g, g, g, 255]).collect(),
            png::ColorType::Indexed => return Err(fail(&"an unexpanded palette")),
        };
        Ok(Self {
            width: info.width,
            height: info.height,
            rgba,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_file_is_an_error_naming_it() {
        let path = Path::new("/nonexistent/stick-solo/picture.png");
        let e = Image::load_png(path).unwrap_err();
        assert!(
            e.to_string()
                .contains("/nonexistent/stick-solo/picture.png"),
            "{e}"
        );
    }

    #[test]
    fn pixels_that_do_not_match_the_size_are_refused_and_nothing_is_written() {
        let path = std::env::temp_dir().join("stick-solo-png-io-short.png");
        let image = Image {
            width: 3,
            height: 2,
            rgba: vec![0; 8],
        };
        let e = image.save_png(&path).unwrap_err();
        assert!(
            e.to_string().contains("8 bytes of pixels for a 3x2 image"),
            "{e}"
        );
        assert!(!path.exists());
        assert!(!path.with_extension("png.partial").exists());
    }

    #[test]
    fn grey_and_rgb_files_read_as_rgba() {
        let dir = std::env::temp_dir();
        for (color, pixels, rgba) in [
            (
                png::ColorType::Grayscale,
                vec![7u8, 200],
                vec![7, 7, 7, 255, 200, 200, 200, 255],
            ),
            (
                png::ColorType::Rgb,
                vec![1, 2, 3, 4, 5, 6],
                vec![1, 2, 3, 255, 4, 5, 6, 255],
            ),
        ] {
            let path = dir.join(format!("stick-solo-png-io-{color:?}.png"));
            let file = std::fs::File::create(&path).unwrap();
            let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), 2, 1);
            encoder.set_color(color);
            let mut w = encoder.write_header().unwrap();
            w.write_image_data(&pixels).unwrap();
            w.finish().unwrap();
            let image = Image::load_png(&path).unwrap();
            assert_eq!(
                image,
                Image {
                    width: 2,
                    height: 1,
                    rgba
                }
            );
        }
    }
}
