//! JSON Schemas of the evaluation contract, generated from the types (schemars): the request file that
//! `mbopt eval` reads ([`RequestFile`](super::request_file::RequestFile)) and the result file it writes
//! (`commands::eval::EvalOutput`). Committed under `docs/schema/`; `tests/suite/eval_contract.rs` regenerates
//! them and fails when the committed files differ.
//!
//! Types of `src/scene/` and `src/metrics/` (the ploughing metrics, the scene layout, the inversion
//! regions) do not derive `JsonSchema` yet: the schema describes them as open objects pointing at the
//! type that defines their fields.

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use std::borrow::Cow;

macro_rules! open_object {
    ($name:ident, $title:literal, $doc:literal) => {
        #[doc = $doc]
        pub struct $name;

        impl JsonSchema for $name {
            fn schema_name() -> Cow<'static, str> {
                Cow::Borrowed($title)
            }
            fn json_schema(_: &mut SchemaGenerator) -> Schema {
                json_schema!({ "type": "object", "description": $doc })
            }
        }
    };
}

open_object!(
    PloughMetricsSchema,
    "PloughMetrics",
    "Everything one ploughing run measures: per bottom forces, wear and furrow width, inversion indices with their standard errors, total draft and wear (fields: `mbopt::scene::evaluate::PloughMetrics`)."
);
open_object!(
    LayoutSchema,
    "Layout",
    "Scene layout at model scale, SI units (fields: `mbopt::scene::plough::Layout`: left_landside_x_m, setback_m, start_gap_m, end_clearance_m, active_margin_m, sample_steps, freeze)."
);
open_object!(
    InversionRegionsSchema,
    "InversionRegions",
    "The inversion index's region boundaries as fractions (fields: `mbopt::metrics::inversion::InversionRegions`: layer_interface, traced_fraction)."
);

/// Pretty JSON text (with a final newline) of the schema of `T`.
pub fn schema_text<T: JsonSchema>() -> String {
    let schema = schemars::schema_for!(T);
    let mut s = serde_json::to_string_pretty(&schema).expect("a schema serialises");
    s.push('\n');
    s
}
