//! The pair markers and light traces over the viewport's picture, in the colours of thesis
//! Table 6.1 (one definition of them: `mirage_render::overlay::legend`).

use super::Editor;
use egui::{Color32, Pos2, Rect, Stroke, Vec2};
use mirage_render::overlay::legend;
use nalgebra::Vector3;

/// Which markers the viewport draws (thesis Table 6.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Markers {
    pub destinations: bool,
    pub sources: bool,
    pub sight: bool,
    pub traces: bool,
}

const fn colour(c: [u8; 3]) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}
const LIGHT_TRACE: Color32 = colour(legend::LIGHT_TRACE);
const LINE_OF_SIGHT: Color32 = colour(legend::LINE_OF_SIGHT);
const DESTINATION: Color32 = colour(legend::DESTINATION);
const SOURCE: Color32 = colour(legend::SOURCE);
/// A pair the solve does not meet (here and in the pair list).
pub(super) const UNMET: Color32 = Color32::from_rgb(230, 40, 40);
/// The plausibility badge: within the limits, and pressed against one.
pub(super) const PLAUSIBLE: Color32 = Color32::from_rgb(40, 160, 70);
pub(super) const HELD: Color32 = Color32::from_rgb(220, 150, 20);

impl Editor {
    /// Every pair's markers (each pair's over the one before it) and the pending destination,
    /// placed by `to_screen`.
    pub(super) fn paint_markers(
        &mut self,
        painter: &egui::Painter,
        to_screen: &impl Fn(&Vector3<f64>) -> Option<Pos2>,
    ) {
        let traces = self.show.traces.then(|| self.session.traces());
        let reports = &self.session.reports;
        for (i, p) in self.session.scene.pairs.iter().enumerate() {
            if let Some(traces) = &traces
                && let Some(path) = &traces[i]
            {
                let pts: Vec<Pos2> = path.iter().filter_map(to_screen).collect();
                painter.add(egui::Shape::line(pts, Stroke::new(2.0, LIGHT_TRACE)));
            }
            if let Some(d) = to_screen(&p.pair.destination()) {
                if self.show.sight {
                    painter.circle_stroke(d, 11.0, Stroke::new(1.5, LINE_OF_SIGHT));
                }
                if self.show.destinations {
                    painter.line_segment(
                        [d - Vec2::new(8.0, 0.0), d + Vec2::new(8.0, 0.0)],
                        Stroke::new(2.0, DESTINATION),
                    );
                    painter.line_segment(
                        [d - Vec2::new(0.0, 8.0), d + Vec2::new(0.0, 8.0)],
                        Stroke::new(2.0, DESTINATION),
                    );
                }
                if reports.get(i).is_some_and(|r| !r.met) {
                    painter.circle_stroke(d, 16.0, Stroke::new(2.5, UNMET));
                }
            }
            if self.show.sources
                && let Some(s) = to_screen(&p.pair.source())
            {
                painter.rect_stroke(
                    Rect::from_center_size(s, Vec2::splat(11.0)),
                    0.0,
                    Stroke::new(2.0, SOURCE),
                    egui::StrokeKind::Middle,
                );
            }
        }
        // Segment pairs: the source and the destination segment, each with its samples.
        for seg in &self.session.scene.segments {
            for (ends, colour, show) in [
                (&seg.source, SOURCE, self.show.sources),
                (&seg.destination, DESTINATION, self.show.destinations),
            ] {
                let (Some(a), Some(b)) = (
                    to_screen(&Vector3::from(ends[0])),
                    to_screen(&Vector3::from(ends[1])),
                ) else {
                    continue;
                };
                if !show {
                    continue;
                }
                painter.line_segment([a, b], Stroke::new(2.0, colour));
                for k in 0..seg.samples {
                    let t = k as f32 / (seg.samples - 1) as f32;
                    painter.circle_filled(a + (b - a) * t, 3.0, colour);
                }
            }
        }
        if let Some(d) = self
            .session
            .pending
            .and_then(|p| to_screen(&Vector3::from(p)))
        {
            painter.circle_stroke(d, 6.0, Stroke::new(2.0, DESTINATION));
        }
    }
}
