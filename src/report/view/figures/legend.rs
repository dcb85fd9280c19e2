//! The legend of a learning-curve chart, styled so curves differ without colour: a dash
//! pattern per family (the categorical parameters), an ordered colour scale for ordered
//! parameters, short labels for the line ends.

use super::super::labels::{display_label, param_text, varying};
use crate::analysis::{ConfigResult, ExperimentResult};
use crate::report::svg::{LegendEntry, LineStyle, palette};

/// Legend entries of `configs`, styled: the family (the categorical parameters) picks
/// the dash pattern, the ordered parameters an ordered colour scale of the family's hue
/// (light to dark); without ordered parameters, families take distinct colours.
pub(super) fn legend_of(
    e: &ExperimentResult,
    configs: &[&ConfigResult],
    exclude: &[String],
) -> Vec<(String, LegendEntry)> {
    struct Item {
        label: String,
        family: String,
        family_name: String,
        order: Vec<f64>,
        ordered_text: String,
    }
    let mut items: Vec<Item> = Vec::new();
    for c in configs {
        let label = display_label(e, c, exclude);
        if items.iter().any(|i| i.label == label) {
            continue;
        }
        let (cat, ord) = varying(e, c, exclude);
        let family_name = cat
            .iter()
            .map(|(p, v)| param_text(p, v))
            .collect::<Vec<_>>()
            .join(", ");
        let family = cat
            .iter()
            .map(|(p, v)| format!("{p}={v}"))
            .collect::<Vec<_>>()
            .join(";");
        items.push(Item {
            label,
            family,
            family_name,
            order: ord.iter().filter_map(|(_, v)| v.as_f64()).collect(),
            ordered_text: ord
                .iter()
                .map(|(p, v)| param_text(p, v))
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let mut families: Vec<String> = Vec::new();
    for i in &items {
        if !families.contains(&i.family) {
            families.push(i.family.clone());
        }
    }
    let any_ordered = items.iter().any(|i| !i.order.is_empty());
    items
        .iter()
        .map(|i| {
            let f = families.iter().position(|x| *x == i.family).unwrap_or(0);
            let colour = if any_ordered {
                let mut ranks: Vec<&Vec<f64>> = items
                    .iter()
                    .filter(|j| j.family == i.family)
                    .map(|j| &j.order)
                    .collect();
                ranks.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
                ranks.dedup();
                let r = ranks.iter().position(|o| **o == i.order).unwrap_or(0);
                palette::ordered(f, r, ranks.len())
            } else {
                palette::categorical(f).to_string()
            };
            let direct = if !i.ordered_text.is_empty() {
                i.ordered_text.clone()
            } else {
                i.family_name.clone()
            };
            (
                i.label.clone(),
                LegendEntry {
                    label: i.label.clone(),
                    style: LineStyle {
                        colour,
                        dash: palette::dash(f),
                    },
                    direct,
                },
            )
        })
        .collect()
}
