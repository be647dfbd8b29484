//! The outline lines among the Hough segments of the sphere's window: parallel to the ellipse's
//! long axis, near the cylinder centre point, scored by their edgels, refined to sub-pixel.
//! Coordinates are the window's pixels (pixel centres at integers).

use crate::ImageLine;

/// The colour image of the window, linearised (`(g / 255)^gamma`), row-major RGB.
pub(crate) struct LinearWindow<'a> {
    pub width: usize,
    pub height: usize,
    pub data: &'a [f32],
}

impl LinearWindow<'_> {
    /// Bilinear interpolation at `(x, y)`; `None` outside the pixel centres' hull.
    fn sample(&self, x: f64, y: f64) -> Option<[f32; 3]> {
        if !(x >= 0.0 && y >= 0.0 && x <= (self.width - 1) as f64 && y <= (self.height - 1) as f64)
            || self.width < 2
            || self.height < 2
        {
            return None;
        }
        let (i, j) = ((x as usize).min(self.width - 2), (y as usize).min(self.height - 2));
        let (fx, fy) = ((x - i as f64) as f32, (y - j as f64) as f32);
        let at = |i: usize, j: usize, c: usize| self.data[(j * self.width + i) * 3 + c];
        Some(std::array::from_fn(|c| {
            let top = at(i, j, c) + fx * (at(i + 1, j, c) - at(i, j, c));
            let bottom = at(i, j + 1, c) + fx * (at(i + 1, j + 1, c) - at(i, j + 1, c));
            top + fy * (bottom - top)
        }))
    }
}

impl LinearWindow<'_> {
    /// `|cos|` of the angle between the colour gradient at pixel `(x, y)` (the principal
    /// direction of the channels' structure tensor, central differences) and the normal of
    /// the unit direction `axis`; 0 at the window's border or where there is no gradient.
    pub fn gradient_across(&self, x: usize, y: usize, axis: (f64, f64)) -> f64 {
        if x == 0 || y == 0 || x + 1 >= self.width || y + 1 >= self.height {
            return 0.0;
        }
        let at = |x: usize, y: usize, c: usize| self.data[(y * self.width + x) * 3 + c];
        let (mut jxx, mut jxy, mut jyy) = (0f32, 0f32, 0f32);
        for c in 0..3 {
            let gx = at(x + 1, y, c) - at(x - 1, y, c);
            let gy = at(x, y + 1, c) - at(x, y - 1, c);
            jxx += gx * gx;
            jxy += gx * gy;
            jyy += gy * gy;
        }
        let (jxx, jxy, jyy) = (jxx as f64, jxy as f64, jyy as f64);
        let norm = (jxx - jyy).hypot(2.0 * jxy);
        if norm == 0.0 {
            return 0.0;
        }
        // cos(2 angle) between the gradient and the axis's normal n: (cos 2g, sin 2g).(cos 2n, sin 2n).
        let (c2g, s2g) = ((jxx - jyy) / norm, 2.0 * jxy / norm);
        let n = (-axis.1, axis.0);
        let (c2n, s2n) = (n.0 * n.0 - n.1 * n.1, 2.0 * n.0 * n.1);
        let cos_2 = (c2g * c2n + s2g * s2n).clamp(-1.0, 1.0);
        (0.5 * (1.0 + cos_2)).sqrt()
    }
}

/// A Hough segment kept as a candidate outline.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    pub line: ImageLine,
    /// Distance of the centre point from the line, pixels.
    pub distance_px: f64,
    /// 0 when the centre point lies on the `+normal` side of the axis from the line's side.
    pub side: usize,
    pub edgels: usize,
    /// The along-line range of the refined line's samples (0 until refined).
    pub span: (f64, f64),
}

/// What a segment must satisfy to be a candidate outline.
pub(crate) struct Gate {
    /// Unit direction of the ellipse's long axis.
    pub axis: (f64, f64),
    pub centre: (f64, f64),
    pub max_angle_rad: f64,
    pub min_distance_px: f64,
    pub max_distance_px: f64,
    pub edgel_distance_px: f64,
}

impl Gate {
    /// The candidate of segment `(x1, y1, x2, y2)` with its edgels counted, or `None` when it
    /// is not parallel to the axis or not at an outline's distance from the centre point.
    pub fn candidate(&self, segment: [i32; 4], edgels: &[(f32, f32)]) -> Option<Candidate> {
        let (a, b) = ((segment[0] as f64, segment[1] as f64), (segment[2] as f64, segment[3] as f64));
        if a == b {
            return None;
        }
        let mut line = ImageLine::through(a, b);
        // Orient along the axis, so that every candidate's normal points the same way.
        if line.direction.0 * self.axis.0 + line.direction.1 * self.axis.1 < 0.0 {
            line = ImageLine::through(b, a);
        }
        let axis_line = ImageLine { point: (0.0, 0.0), direction: self.axis };
        if line.angle_to(&axis_line) > self.max_angle_rad {
            return None;
        }
        let offset = line.signed_distance(self.centre);
        let distance_px = offset.abs();
        if distance_px < self.min_distance_px || distance_px > self.max_distance_px {
            return None;
        }
        let edgels = count_on(&line, edgels, self.edgel_distance_px);
        Some(Candidate { line, distance_px, side: usize::from(offset < 0.0), edgels, span: (0.0, 0.0) })
    }
}

/// Edgels within `tolerance_px` of the (infinite) line.
fn count_on(line: &ImageLine, edgels: &[(f32, f32)], tolerance_px: f64) -> usize {
    let (n, p) = (line.normal(), line.point);
    let (nx, ny, c, t) = (n.0 as f32, n.1 as f32, (p.0 * n.0 + p.1 * n.1) as f32, tolerance_px as f32);
    edgels.iter().filter(|(x, y)| (x * nx + y * ny - c).abs() <= t).count()
}

/// The outcome of choosing the two outlines among the candidates.
pub(crate) enum Choice {
    Pair([Candidate; 2]),
    /// No candidate on this side.
    MissingSide(usize),
    /// Candidates on both sides, but no pair whose separation is near the expected width.
    NoPair,
}

/// The best pair of outlines, one per side: of the pairs whose separation lies within
/// `max_width_error_px` of the expected width (twice `expected_half_px`), those with at least
/// `tie_fraction` of the most edgels (the paper's score, summed over the pair) are equally
/// plausible, and the one whose separation is nearest the expected width wins. A cylinder's
/// shading (a lit top, a dark underside) draws edges inside its outline as long as the
/// outline; the point count's width tells them apart, while the click's error (which moves the
/// centre point across the cylinder) cancels in the separation.
pub(crate) fn best_pair(
    candidates: &[Candidate],
    expected_half_px: f64,
    tie_fraction: f64,
    max_width_error_px: f64,
) -> Choice {
    if let Some(side) = (0..2).find(|&side| !candidates.iter().any(|c| c.side == side)) {
        return Choice::MissingSide(side);
    }
    let width_error = |a: &Candidate, b: &Candidate| (a.distance_px + b.distance_px - 2.0 * expected_half_px).abs();
    let pairs: Vec<[Candidate; 2]> = candidates
        .iter()
        .filter(|a| a.side == 0)
        .flat_map(|a| candidates.iter().filter(|b| b.side == 1).map(move |b| [*a, *b]))
        .filter(|[a, b]| width_error(a, b) <= max_width_error_px)
        .collect();
    let Some(most) = pairs.iter().map(|[a, b]| a.edgels + b.edgels).max() else {
        return Choice::NoPair;
    };
    pairs
        .into_iter()
        .filter(|[a, b]| (a.edgels + b.edgels) as f64 >= tie_fraction * most as f64)
        .min_by(|[a, b], [c, d]| width_error(a, b).total_cmp(&width_error(c, d)))
        .map_or(Choice::NoPair, Choice::Pair)
}

/// The line refined to sub-pixel: through each edgel on `line` (within `tolerance_px`), the
/// profile along the line's normal of the linear colour gradient's magnitude (the root sum of
/// squares of the channels' derivatives: a blurred colour step gives the blur's line spread
/// function, symmetric about the edge); its local maximum within `search_px` of the edgel,
/// located by a Gaussian (log-parabola) fit to three samples. The samples whose colour step
/// agrees with the mean step (one polarity) are fitted by a line (least squares, refitted
/// without samples beyond 2.5 robust deviations, at least 0.2 px). Returns the refined line,
/// the along-line range of its samples and their number.
pub(crate) fn refine(
    line: &ImageLine,
    edgels: &[(f32, f32)],
    tolerance_px: f64,
    search_px: f64,
    image: &LinearWindow,
) -> Option<(ImageLine, (f64, f64), usize)> {
    let mut on_line: Vec<(f64, f64, f64)> = edgels
        .iter()
        .map(|&(x, y)| (x as f64, y as f64))
        .map(|p| (line.along(p), line.signed_distance(p), p.0, p.1))
        .filter(|q| q.1.abs() <= tolerance_px)
        .map(|q| (q.0, q.2, q.3))
        .collect();
    on_line.sort_by(|a, b| a.0.total_cmp(&b.0));
    let search = search_px.ceil().max(1.0) as i64;
    let k_max = search + 2;
    let n = line.normal();
    let mut samples: Vec<(f64, f64, [f32; 3])> = Vec::with_capacity(on_line.len());
    let mut profile = vec![[0f32; 3]; (2 * k_max + 1) as usize];
    'edgels: for &(s, x, y) in &on_line {
        for (i, k) in (-k_max..=k_max).enumerate() {
            match image.sample(x + k as f64 * n.0, y + k as f64 * n.1) {
                Some(value) => profile[i] = value,
                None => continue 'edgels,
            }
        }
        // Central differences at offsets -(k_max-1)..=(k_max-1).
        let step = |k: i64| -> [f32; 3] {
            let (a, b) = (profile[(k + 1 + k_max) as usize], profile[(k - 1 + k_max) as usize]);
            std::array::from_fn(|c| 0.5 * (a[c] - b[c]))
        };
        let magnitude = |k: i64| step(k).iter().map(|g| g * g).sum::<f32>().sqrt();
        let peak = (-search..=search)
            .filter(|&k| (k as f64).abs() <= search_px + 0.5)
            .filter(|&k| magnitude(k) > 0.0 && magnitude(k) >= magnitude(k - 1) && magnitude(k) >= magnitude(k + 1))
            .max_by(|&a, &b| magnitude(a).total_cmp(&magnitude(b)));
        let Some(k) = peak else { continue };
        let (a, b, c) = (magnitude(k - 1), magnitude(k), magnitude(k + 1));
        let delta = if a > 0.0 && c > 0.0 {
            let (la, lb, lc) = (a.ln(), b.ln(), c.ln());
            0.5 * (la - lc) / (la - 2.0 * lb + lc)
        } else {
            0.5 * (a - c) / (a - 2.0 * b + c)
        };
        let delta = if delta.is_finite() { delta.clamp(-0.5, 0.5) } else { 0.0 };
        samples.push((s, line.signed_distance((x, y)) + k as f64 + delta as f64, step(k)));
    }
    let mean_step: [f32; 3] = std::array::from_fn(|c| samples.iter().map(|s| s.2[c]).sum::<f32>());
    let agrees = |g: &[f32; 3]| g.iter().zip(&mean_step).map(|(a, b)| a * b).sum::<f32>() > 0.0;
    let mut kept: Vec<(f64, f64)> = samples.iter().filter(|s| agrees(&s.2)).map(|s| (s.0, s.1)).collect();
    let (mut offset, mut slope, mut centre) = fit_line(&kept)?;
    let residuals: Vec<f64> = kept.iter().map(|&(s, o)| (o - offset - slope * (s - centre)).abs()).collect();
    let limit = (2.5 * 1.4826 * crate::median(&residuals)).max(0.2);
    kept = kept.into_iter().zip(residuals).filter(|(_, r)| *r <= limit).map(|(k, _)| k).collect();
    (offset, slope, centre) = fit_line(&kept)?;
    let point = line.at(centre);
    let refined = ImageLine {
        point: (point.0 + offset * n.0, point.1 + offset * n.1),
        direction: {
            let (dx, dy) = (line.direction.0 + slope * n.0, line.direction.1 + slope * n.1);
            let norm = dx.hypot(dy);
            (dx / norm, dy / norm)
        },
    };
    let first = kept.first().map_or(0.0, |k| k.0) - centre;
    let last = kept.last().map_or(0.0, |k| k.0) - centre;
    Some((refined, (first, last), kept.len()))
}

/// Least squares `o = offset + slope (s - centre)` with `centre` the mean `s`; `None` for fewer
/// than 5 samples.
fn fit_line(samples: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    if samples.len() < 5 {
        return None;
    }
    let n = samples.len() as f64;
    let centre = samples.iter().map(|s| s.0).sum::<f64>() / n;
    let offset = samples.iter().map(|s| s.1).sum::<f64>() / n;
    let sss: f64 = samples.iter().map(|s| (s.0 - centre).powi(2)).sum();
    let sso: f64 = samples.iter().map(|s| (s.0 - centre) * (s.1 - offset)).sum();
    let slope = if sss > 0.0 { sso / sss } else { 0.0 };
    Some((offset, slope, centre))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refine_finds_a_blurred_step_at_its_sub_pixel_row() {
        // A horizontal step at row 10.3 blurred by a Gaussian of 0.8 px, in linear light.
        let (w, h) = (40usize, 21usize);
        let erf_cdf = crate::edge::tests::normal_cdf;
        // Equal brightness, different colours: (0.6, 0.3, 0.2) above, (0.2, 0.5, 0.4) below.
        let data: Vec<f32> = (0..h)
            .flat_map(|j| (0..w).map(move |_| j))
            .flat_map(|j| {
                let t = erf_cdf((j as f64 - 10.3) / 0.8) as f32;
                [0.6 - 0.4 * t, 0.3 + 0.2 * t, 0.2 + 0.2 * t]
            })
            .collect();
        let image = LinearWindow { width: w, height: h, data: &data };
        let edgels: Vec<(f32, f32)> = (2..38).map(|x| (x as f32, 10.0)).collect();
        let (line, _, n) = refine(&ImageLine::through((0.0, 10.0), (39.0, 10.0)), &edgels, 1.0, 1.0, &image).unwrap();
        assert_eq!(n, 36);
        assert!((line.point.1 - 10.3).abs() < 0.02 && line.direction.1.abs() < 1e-6, "{line:?}");
    }
}
