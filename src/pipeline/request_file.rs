//! The request file `mbopt eval` reads (JSON; schema `docs/schema/eval-request.schema.json`): an
//! [`EvalRequest`] whose soil and fidelity may also be given by name or path. A string is a path when it
//! has an extension or a `/` (relative to the request file's folder), else a preset name: soil `paper`
//! (the paper's table, `SoilFile::paper`), fidelity `micro`, `tiny`, `screening`, `standard`, `paper`
//! (`config::fidelity::resolve`). Resolving gives the same request, and so the same cache key, as the
//! inline sections would.

use super::request::EvalRequest;
use super::schema::LayoutSchema;
use crate::config::design::DesignFile;
use crate::config::fidelity::{self, FidelitySection};
use crate::config::soil::SoilFile;
use crate::fea::FeaOptions;
use crate::scene::plough::Layout;
use anyhow::Result;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// A soil or fidelity section inline, or a preset name or file path (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
#[schemars(rename = "{T}OrName")]
pub enum PresetOr<T> {
    /// A preset name or a path to a TOML file (relative to the request file).
    Name(String),
    /// The section itself.
    Inline(T),
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for PresetOr<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = PresetOr<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a preset name, a file path or an object")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Ok(PresetOr::Name(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                // Errors inside the object keep their line and column.
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(PresetOr::Inline)
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

/// What a request file holds (the fields of [`EvalRequest`], soil and fidelity also by name or path).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "mbopt evaluation request")]
pub struct RequestFile {
    /// The design file's sections (`[design]`, `[profile]`, optional `[mesh]`), full-scale mm and degrees.
    pub design: DesignFile,
    /// Soil and tool materials: `"paper"`, a soil file path, or the soil file's sections.
    pub soil: PresetOr<SoilFile>,
    /// Fidelity: a preset name, a fidelity file path, or the `[fidelity]` section.
    pub fidelity: PresetOr<FidelitySection>,
    /// Travel speeds [m/s], 0.1 … 3.
    pub speeds_m_s: Vec<f64>,
    /// Seed of the settled bed.
    pub seed: u64,
    /// Scene layout at model scale; omitted = the default for the design's scale and the fidelity.
    #[serde(default)]
    #[schemars(with = "Option<LayoutSchema>")]
    pub layout: Option<Layout>,
    /// Stress model options; omitted = 2 mm plate, frog mount, the soil file's tool steel (E, ν, yield).
    #[serde(default)]
    pub stress: Option<FeaOptions>,
}

/// Soil preset names.
pub const SOIL_PRESETS: [&str; 1] = ["paper"];

fn is_path(s: &str) -> bool {
    s.contains('/') || Path::new(s).extension().is_some()
}

fn relative_to(request: &Path, s: &str) -> PathBuf {
    let p = Path::new(s);
    match request.parent() {
        Some(dir) if p.is_relative() => dir.join(p),
        _ => p.to_path_buf(),
    }
}

impl RequestFile {
    /// The request, with names and paths resolved (`path` is the request file: paths are relative to its
    /// folder, and errors name it and the field).
    pub fn resolve(self, path: &Path) -> Result<EvalRequest> {
        let field =
            |f: &str, e: anyhow::Error| anyhow::anyhow!("{}: field `{f}`: {e:#}", path.display());
        let soil = match self.soil {
            PresetOr::Inline(s) => s,
            PresetOr::Name(s) if is_path(&s) => {
                SoilFile::load(&relative_to(path, &s)).map_err(|e| field("soil", e.into()))?
            }
            PresetOr::Name(s) if s == "paper" => SoilFile::paper(),
            PresetOr::Name(s) => {
                return Err(field(
                    "soil",
                    anyhow::anyhow!(
                        "no soil preset `{s}`: give a soil file path (….toml) or one of {}",
                        SOIL_PRESETS.join(", ")
                    ),
                ))
            }
        };
        let fidelity = match self.fidelity {
            PresetOr::Inline(f) => f,
            PresetOr::Name(s) => {
                let name = if is_path(&s) {
                    relative_to(path, &s).display().to_string()
                } else {
                    s
                };
                fidelity::resolve(&name)
                    .map_err(|e| field("fidelity", e.into()))?
                    .fidelity
            }
        };
        let req = EvalRequest {
            design: self.design,
            soil,
            fidelity,
            speeds_m_s: self.speeds_m_s,
            seed: self.seed,
            layout: self.layout,
            stress: self.stress,
        }
        .with_tool_plate();
        req.validate(path)?;
        Ok(req)
    }
}

/// Parses and resolves the text of a request file (`path` names it in errors, with line and column for
/// syntax errors, unknown fields and wrong types).
pub fn parse_request(text: &str, path: &Path) -> Result<EvalRequest> {
    let file: RequestFile = serde_json::from_str(text).map_err(|e| {
        anyhow::anyhow!(
            "{}: line {}, column {}: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    file.resolve(path)
}
