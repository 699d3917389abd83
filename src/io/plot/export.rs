//! The figure's SVG as PNG (300 dpi, through resvg) or PDF (vectors and embedded text, through
//! svg2pdf), from one parsed tree, its text in DejaVu Sans from the `dejavu` crate: a fresh machine
//! needs no font of its own.

use std::sync::{Arc, OnceLock};

use crate::io::error::{IoError, Result};
use resvg::usvg;

/// Resolution of a PNG (dots per inch).
pub const PNG_DPI: f32 = 300.0;

/// The fonts the figures use, loaded once.
fn fonts() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.load_font_data(dejavu::sans::bold().to_vec());
        Arc::new(db)
    })
    .clone()
}

fn tree(svg: &str) -> Result<usvg::Tree> {
    let options = usvg::Options { fontdb: fonts(), font_family: "DejaVu Sans".into(), ..usvg::Options::default() };
    usvg::Tree::from_str(svg, &options)
        .map_err(|e| IoError::Encode { what: "the figure's SVG (a bug in flexlink)", reason: e.to_string() })
}

/// The SVG rendered as PNG bytes at [`PNG_DPI`].
pub fn png(svg: &str) -> Result<Vec<u8>> {
    let tree = tree(svg)?;
    // The tree's size is in CSS pixels (96 per inch).
    let scale = PNG_DPI / 96.0;
    let size = tree.size();
    let (w, h) = ((size.width() * scale).ceil() as u32, (size.height() * scale).ceil() as u32);
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h)
        .ok_or(IoError::Encode { what: "the PNG", reason: format!("a figure too large ({w} x {h} pixels)") })?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, resvg::tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    // The page is opaque white, so the premultiplied pixels are the straight ones; drop alpha.
    let rgb: Vec<u8> = pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // The resolution, so that a typesetter places the figure at its size: dots per metre.
    let per_metre = (PNG_DPI / 0.0254).round() as u32;
    encoder.set_pixel_dims(Some(png::PixelDimensions { xppu: per_metre, yppu: per_metre, unit: png::Unit::Meter }));
    encoder.set_compression(png::Compression::Best);
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(&rgb).map_err(png_error)?;
    writer.finish().map_err(png_error)?;
    Ok(bytes)
}

/// The SVG as PDF bytes (vectors, text embedded).
pub fn pdf(svg: &str) -> Result<Vec<u8>> {
    let tree = tree(svg)?;
    // usvg sizes the tree in CSS pixels (96 per inch); so must the page be, to come out 17 cm wide.
    svg2pdf::to_pdf(&tree, svg2pdf::ConversionOptions::default(), svg2pdf::PageOptions { dpi: 96.0 })
        .map_err(|e| IoError::Encode { what: "the figure as PDF", reason: e.to_string() })
}

fn png_error(e: png::EncodingError) -> IoError {
    IoError::Encode { what: "the PNG", reason: e.to_string() }
}
