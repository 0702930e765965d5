//! Profile plot: the trimming profile in the XOZ plane with its construction points and the soil slice OPQR.

use crate::geometry::profile::Profile;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Axis ranges with equal aspect around `points`: pad the shorter extent to the plot area's ratio
/// (800×600 drawing minus margins ≈ 1.45).
fn equal_aspect<'a>(points: impl IntoIterator<Item = &'a (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, z) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        z0 = z0.min(z);
        z1 = z1.max(z);
    }
    let pad = 0.08 * (x1 - x0).max(z1 - z0);
    let (mut xr, mut zr) = ((x0 - pad, x1 + pad), (z0 - pad, z1 + pad));
    let ratio = 1.45;
    let (w, h) = (xr.1 - xr.0, zr.1 - zr.0);
    if w / h > ratio {
        let extra = (w / ratio - h) / 2.0;
        zr = (zr.0 - extra, zr.1 + extra);
    } else {
        let extra = (h * ratio - w) / 2.0;
        xr = (xr.0 - extra, xr.1 + extra);
    }
    (xr, zr)
}

type ProfileChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// White canvas and the XOZ axes [mm] at equal aspect around `points`.
fn profile_chart<'a, 'p, DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    points: impl IntoIterator<Item = &'p (f64, f64)>,
) -> Result<ProfileChart<'a, DB>, String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (xr, zr) = equal_aspect(points);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(xr.0..xr.1, zr.0..zr.1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("x, lateral [mm, model scale]")
        .y_desc("z, height [mm]")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    Ok(chart)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    p: &Profile,
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let mm = |q: [f64; 2]| (q[0] * 1e3, q[1] * 1e3);
    let poly: Vec<(f64, f64)> = p
        .polygon(p.perimeter() / 600.0)
        .into_iter()
        .map(mm)
        .collect();
    let corners: Vec<(f64, f64)> = p.points.iter().map(|q| mm(q.at)).collect();
    let mut chart = profile_chart(&root, title, poly.iter().chain(&corners))?;
    let slice: Vec<(f64, f64)> = p.slice.iter().map(|&q| mm(q)).collect();
    chart
        .draw_series(std::iter::once(Polygon::new(
            slice.clone(),
            RGBColor(205, 170, 125).mix(0.45),
        )))
        .map_err(e)?
        .label("soil slice OPQR")
        .legend(|(x, y)| {
            Rectangle::new(
                [(x, y - 5), (x + 15, y + 5)],
                RGBColor(205, 170, 125).filled(),
            )
        });
    let mut closed = poly.clone();
    closed.push(poly[0]);
    chart
        .draw_series(LineSeries::new(closed, BLUE.stroke_width(2)))
        .map_err(e)?
        .label(format!("{:?} profile", p.kind).to_lowercase())
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLUE.stroke_width(2)));
    // Merge labels of coincident points ("B = B1").
    let mut labels: Vec<((f64, f64), String)> = Vec::new();
    for q in &p.points {
        let at = mm(q.at);
        if let Some(l) = labels
            .iter_mut()
            .find(|(a, _)| (a.0 - at.0).hypot(a.1 - at.1) < 1e-6)
        {
            l.1 = format!("{} = {}", l.1, q.name);
        } else {
            labels.push((at, q.name.clone()));
        }
    }
    for name in ["P", "Q"] {
        let i = if name == "P" { 1 } else { 2 };
        labels.push((slice[i], name.to_string()));
    }
    chart
        .draw_series(labels.iter().map(|(at, name)| {
            EmptyElement::at(*at)
                + Circle::new((0, 0), 3, RED.filled())
                + Text::new(name.clone(), (5, -15), ("sans-serif", 14))
        }))
        .map_err(e)?;
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(|x| x.to_string())
}

/// Write `<stem>.svg` and `<stem>.png`.
pub fn write_profile_plot(stem: &Path, p: &Profile, title: &str) -> Result<(), String> {
    super::register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    super::draw_atomic(&svg, |tmp| {
        draw(
            SVGBackend::new(tmp, (800, 600)).into_drawing_area(),
            p,
            title,
        )
    })
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    super::draw_atomic(&png, |tmp| {
        draw(
            BitMapBackend::new(tmp, (800, 600)).into_drawing_area(),
            p,
            title,
        )
    })
    .map_err(|e| format!("{}: {e}", png.display()))?;
    Ok(())
}

fn draw_path<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    members: &[(String, Profile)],
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let mm = |q: [f64; 2]| (q[0] * 1e3, q[1] * 1e3);
    let polys: Vec<Vec<(f64, f64)>> = members
        .iter()
        .map(|(_, p)| {
            let mut v: Vec<(f64, f64)> = p
                .polygon(p.perimeter() / 600.0)
                .into_iter()
                .map(mm)
                .collect();
            v.push(v[0]);
            v
        })
        .collect();
    let mut chart = profile_chart(&root, title, polys.iter().flatten())?;
    if let Some((_, p)) = members.first() {
        let slice: Vec<(f64, f64)> = p.slice.iter().map(|&q| mm(q)).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                slice,
                RGBColor(205, 170, 125).mix(0.45),
            )))
            .map_err(e)?
            .label("soil slice OPQR")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 5), (x + 15, y + 5)],
                    RGBColor(205, 170, 125).filled(),
                )
            });
    }
    // Blue (first member) to red (last).
    let n = members.len().max(2) - 1;
    for (i, ((label, _), poly)) in members.iter().zip(polys).enumerate() {
        let f = i as f64 / n as f64;
        let colour = RGBColor((30.0 + 200.0 * f) as u8, 60, (230.0 - 200.0 * f) as u8);
        chart
            .draw_series(LineSeries::new(poly, colour.stroke_width(2)))
            .map_err(e)?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 15, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(e)?;
    root.present().map_err(|x| x.to_string())
}

/// Write `<stem>.svg` and `<stem>.png`: the outlines of several profiles (e.g. members of the profile family
/// along a path), coloured from the first to the last, with the first one's soil slice.
pub fn write_profile_path_plot(
    stem: &Path,
    members: &[(String, Profile)],
    title: &str,
) -> Result<(), String> {
    super::register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    super::draw_atomic(&svg, |tmp| {
        draw_path(
            SVGBackend::new(tmp, (800, 600)).into_drawing_area(),
            members,
            title,
        )
    })
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    super::draw_atomic(&png, |tmp| {
        draw_path(
            BitMapBackend::new(tmp, (800, 600)).into_drawing_area(),
            members,
            title,
        )
    })
    .map_err(|e| format!("{}: {e}", png.display()))?;
    Ok(())
}
