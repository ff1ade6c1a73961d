//! A status line burnt into each frame after read-back (simulated time, task scales, RCM
//! error, saturated joints, e-stop): white text on a dark band at the bottom left, drawn
//! on the CPU with the figures' font so the GPU pipeline stays one pass.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};

use crate::RenderError;

use pivot_twin::record::font::FONT;

/// Text drawer for one picture size.
pub struct Hud {
    font: FontRef<'static>,
    /// Text height (px).
    size: f32,
    width: u32,
    height: u32,
}

impl Hud {
    pub fn new(width: u32, height: u32) -> Result<Hud, RenderError> {
        let font = FontRef::try_from_slice(FONT)
            .map_err(|e| RenderError::Gpu(format!("the bundled font: {e}")))?;
        Ok(Hud {
            font,
            size: (height as f32 / 36.0).clamp(9.0, 40.0),
            width,
            height,
        })
    }

    /// Draws `text` (one line) over `rgba` (width × height × 4, rows top to bottom).
    pub fn draw(&self, rgba: &mut [u8], text: &str) {
        let scaled = self.font.as_scaled(PxScale::from(self.size));
        let margin = (self.size * 0.5).round();
        let text_width: f32 = text
            .chars()
            .map(|c| scaled.h_advance(scaled.glyph_id(c)))
            .sum();
        let band_h = (scaled.ascent() - scaled.descent() + margin).ceil() as u32;
        let band_w = (text_width + 2.0 * margin).ceil() as u32;
        let (w, h) = (self.width, self.height);
        let top = h.saturating_sub(band_h);
        // The band: the picture darkened to a third under it.
        for y in top..h {
            for x in 0..band_w.min(w) {
                let i = ((y * w + x) * 4) as usize;
                for c in &mut rgba[i..i + 3] {
                    *c = (*c as u16 * 85 / 255) as u8;
                }
            }
        }
        let baseline = top as f32 + margin * 0.5 + scaled.ascent();
        let mut x = margin;
        let mut previous = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                x += scaled.kern(p, id);
            }
            previous = Some(id);
            let glyph = id.with_scale_and_position(self.size, point(x, baseline));
            x += scaled.h_advance(id);
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue; // a space
            };
            let bounds = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                let px = bounds.min.x as i64 + gx as i64;
                let py = bounds.min.y as i64 + gy as i64;
                if px < 0 || py < 0 || px >= w as i64 || py >= h as i64 {
                    return;
                }
                let i = ((py as u32 * w + px as u32) * 4) as usize;
                let a = coverage.clamp(0.0, 1.0);
                for c in &mut rgba[i..i + 3] {
                    *c = (*c as f32 * (1.0 - a) + 255.0 * a).round() as u8;
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Text lands inside its band at the bottom left and nowhere else; the band darkens
    /// what it covers.
    #[test]
    fn the_status_line_stays_in_its_band() {
        let (w, h) = (320u32, 180u32);
        let grey = 120u8;
        let mut rgba = vec![grey; (w * h * 4) as usize];
        let hud = Hud::new(w, h).unwrap();
        hud.draw(&mut rgba, "t = 1.234 s  E-STOP");
        let px = |x: u32, y: u32| rgba[((y * w + x) * 4) as usize];
        let (mut bright, mut changed_outside) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let v = px(x, y);
                let in_band = y >= h - 20 && x < 200;
                if v > grey + 40 {
                    bright += 1;
                }
                if v != grey && !in_band {
                    changed_outside += 1;
                }
            }
        }
        assert!(bright > 40, "text drawn: {bright} bright pixels");
        assert_eq!(changed_outside, 0);
        assert_eq!(px(1, h - 1), (grey as u16 * 85 / 255) as u8);
        assert_eq!(px(w - 1, h - 1), grey, "the band ends after the text");
    }
}
