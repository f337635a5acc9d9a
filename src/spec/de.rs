//! Hand-written `Deserialize` for the tagged `train` (and `sweep.trains`) and
//! `irregularity` objects and for `train.cars` (openapi.yaml, `JobSpec`).
//!
//! serde's derived internally tagged and untagged enums buffer the input
//! before choosing a variant, which loses the path of any error inside it (a
//! bad `/train/cars/2/k_p` would be reported at `/train`), cannot default a
//! missing tag, and does not combine with `deny_unknown_fields`. So these
//! read the object key by key instead: every key names one typed slot
//! whatever the kind (no two kinds share a key with different types), each
//! value is deserialised straight from the input (keeping its path for
//! `serde_path_to_error`), and a key the kind does not take is rejected as
//! soon as both are known:
//!
//! - `kind` already read: the key is refused as it is read (pointer to the key);
//! - key read before `kind`: `kind` is refused (pointer to `kind`);
//! - `kind` absent: the default kind's fields are checked at the end (pointer
//!   to the object, whose missing `kind` is the problem).

use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};

use super::{
    AxleSpec, CarSpec, CarsSpec, GermanSpec, HarmonicSpec, InterferenceLevel, IrregularitySpec,
    ModulationSpec, MovingForcesSpec, ProfileSpec, RailsSpec, SprungTrainSpec, SweepTrain,
    TrainSpec,
};
use crate::model::presets;

/// The kinds of one tagged object and the fields each takes (besides `kind`).
struct Tagging {
    /// What the object is, for messages ("train").
    what: &'static str,
    kinds: &'static [(&'static str, &'static [&'static str])],
    /// Index into `kinds` when `kind` is absent.
    default_kind: usize,
}

const TRAIN: Tagging = Tagging {
    what: "train",
    kinds: &[
        ("sprung", &["cars", "car_length", "speed_kmh"]),
        ("moving_forces", &["speed_kmh", "axles"]),
        ("preset", &["name", "speed_kmh"]),
    ],
    default_kind: 0,
};

/// A train of `sweep.trains`: the kinds of [`TRAIN`] without `speed_kmh`
/// (the sweep gives the speeds).
const SWEEP_TRAIN: Tagging = Tagging {
    what: "sweep train",
    kinds: &[
        ("sprung", &["cars", "car_length", "label"]),
        ("moving_forces", &["axles", "label"]),
        ("preset", &["name", "label"]),
    ],
    default_kind: 0,
};

const IRREGULARITY: Tagging = Tagging {
    what: "irregularity",
    kinds: &[
        (
            "german",
            &[
                "level",
                "seed",
                "length",
                "omega_min",
                "omega_max",
                "bands",
                "rails",
                "modulation",
            ],
        ),
        ("none", &[]),
        (
            "harmonic",
            &["amplitude", "wavelength", "phase", "modulation"],
        ),
        ("profile", &["start", "spacing", "values", "modulation"]),
    ],
    default_kind: 0,
};

impl Tagging {
    fn name(&self, kind: usize) -> &'static str {
        self.kinds[kind].0
    }

    fn takes(&self, kind: usize, field: &str) -> bool {
        self.kinds[kind].1.contains(&field)
    }

    /// The key as a `'static` field name, if any kind takes it.
    fn field(&self, key: &str) -> Option<&'static str> {
        self.kinds
            .iter()
            .flat_map(|(_, fields)| fields.iter())
            .find(|f| **f == key)
            .copied()
    }

    /// "`a`, `b`" (or "no other fields"), for messages.
    fn expected(&self, kind: usize) -> String {
        let fields = self.kinds[kind].1;
        if fields.is_empty() {
            return "no other fields".to_owned();
        }
        fields
            .iter()
            .map(|f| format!("`{f}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn not_taken(&self, kind: usize, field: &str) -> String {
        format!(
            "unknown field `{field}` for a {} of kind `{}`, expected `kind` or {}",
            self.what,
            self.name(kind),
            self.expected(kind)
        )
    }
}

/// One key of a tagged object.
enum Key {
    Kind,
    Field(&'static str),
}

/// Reads a key, refusing it at once if no kind takes it, or if `kind` is
/// already known and does not take it.
struct KeySeed<'a> {
    tagging: &'a Tagging,
    kind: Option<usize>,
}

impl<'de> DeserializeSeed<'de> for KeySeed<'_> {
    type Value = Key;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Key, D::Error> {
        deserializer.deserialize_identifier(self)
    }
}

impl<'de> Visitor<'de> for KeySeed<'_> {
    type Value = Key;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a field of a {}", self.tagging.what)
    }

    fn visit_str<E: de::Error>(self, key: &str) -> Result<Key, E> {
        if key == "kind" {
            return Ok(Key::Kind);
        }
        match (self.tagging.field(key), self.kind) {
            (Some(field), None) => Ok(Key::Field(field)),
            (Some(field), Some(kind)) if self.tagging.takes(kind, field) => Ok(Key::Field(field)),
            (_, Some(kind)) => Err(E::custom(self.tagging.not_taken(kind, key))),
            (None, None) => {
                let all: Vec<String> = (0..self.tagging.kinds.len())
                    .map(|k| format!("{} ({})", self.tagging.name(k), self.tagging.expected(k)))
                    .collect();
                Err(E::custom(format!(
                    "unknown field `{key}` of a {}, expected `kind` or a field of its kind: {}",
                    self.tagging.what,
                    all.join("; ")
                )))
            }
        }
    }
}

/// Reads the `kind` value, refusing it if it does not take a field already read.
struct KindSeed<'a> {
    tagging: &'a Tagging,
    seen: &'a [&'static str],
}

impl<'de> DeserializeSeed<'de> for KindSeed<'_> {
    type Value = usize;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<usize, D::Error> {
        deserializer.deserialize_str(self)
    }
}

impl<'de> Visitor<'de> for KindSeed<'_> {
    type Value = usize;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let names: Vec<String> = self
            .tagging
            .kinds
            .iter()
            .map(|(name, _)| format!("`{name}`"))
            .collect();
        write!(f, "one of {}", names.join(", "))
    }

    fn visit_str<E: de::Error>(self, value: &str) -> Result<usize, E> {
        let Some(kind) = self
            .tagging
            .kinds
            .iter()
            .position(|(name, _)| *name == value)
        else {
            let names: Vec<&str> = self.tagging.kinds.iter().map(|(name, _)| *name).collect();
            return Err(E::custom(format!(
                "unknown {} kind `{value}`, expected one of: {}",
                self.tagging.what,
                names.join(", ")
            )));
        };
        match self.seen.iter().find(|f| !self.tagging.takes(kind, f)) {
            Some(field) => Err(E::custom(format!(
                "a {} of kind `{value}` does not take the field `{field}` given before it \
                 (expected {})",
                self.tagging.what,
                self.tagging.expected(kind)
            ))),
            None => Ok(kind),
        }
    }
}

/// Reads a tagged object: `slot` deserialises the value of one field into
/// the caller's bag of slots; returns the kind and the fields seen.
fn read_tagged<'de, A: MapAccess<'de>>(
    tagging: &Tagging,
    mut map: A,
    mut slot: impl FnMut(&'static str, &mut A) -> Result<(), A::Error>,
) -> Result<usize, A::Error> {
    let mut kind = None;
    let mut seen: Vec<&'static str> = Vec::new();
    while let Some(key) = map.next_key_seed(KeySeed { tagging, kind })? {
        match key {
            Key::Kind if kind.is_some() => return Err(de::Error::duplicate_field("kind")),
            Key::Kind => {
                kind = Some(map.next_value_seed(KindSeed {
                    tagging,
                    seen: &seen,
                })?)
            }
            Key::Field(field) if seen.contains(&field) => {
                return Err(de::Error::duplicate_field(field));
            }
            Key::Field(field) => {
                seen.push(field);
                slot(field, &mut map)?;
            }
        }
    }
    match kind {
        Some(kind) => Ok(kind),
        None => {
            let kind = tagging.default_kind;
            match seen.iter().find(|f| !tagging.takes(kind, f)) {
                Some(field) => Err(de::Error::custom(format!(
                    "field `{field}` needs an explicit `kind`: without one the {} is `{}`, \
                     which takes {}",
                    tagging.what,
                    tagging.name(kind),
                    tagging.expected(kind)
                ))),
                None => Ok(kind),
            }
        }
    }
}

/// A `Visitor` of a map, for the irregularity object.
struct MapVisitor<T>(&'static str, PhantomData<T>);

impl<'de> Deserialize<'de> for TrainSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer
            .deserialize_map(TrainVisitor(&TRAIN))
            .map(|(train, _)| train)
    }
}

impl<'de> Deserialize<'de> for SweepTrain {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer
            .deserialize_map(TrainVisitor(&SWEEP_TRAIN))
            .map(|(train, label)| SweepTrain { train, label })
    }
}

/// A train object of [`TRAIN`] or [`SWEEP_TRAIN`] (whose speed stays the
/// default), and its `label` (a sweep train's; a preset's name by default).
struct TrainVisitor(&'static Tagging);

impl<'de> Visitor<'de> for TrainVisitor {
    type Value = (TrainSpec, Option<String>);

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a {} object", self.0.what)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        let (mut cars, mut car_length, mut speed_kmh, mut axles) = (None, None, None, None);
        let (mut preset, mut label) = (None, None);
        let kind = read_tagged(self.0, map, |field, map| {
            match field {
                "cars" => cars = Some(map.next_value::<CarsSpec>()?),
                "car_length" => car_length = Some(map.next_value::<f64>()?),
                "speed_kmh" => speed_kmh = Some(map.next_value::<f64>()?),
                "axles" => axles = Some(map.next_value::<Vec<AxleSpec>>()?),
                "name" => preset = Some(map.next_value_seed(PresetSeed)?),
                "label" => label = Some(map.next_value::<String>()?),
                _ => unreachable!("`TRAIN` lists `{field}` but no slot reads it"),
            }
            Ok(())
        })?;
        let train = match self.0.name(kind) {
            "sprung" => {
                let d = SprungTrainSpec::default();
                TrainSpec::Sprung(SprungTrainSpec {
                    cars: cars.unwrap_or(d.cars),
                    car_length: car_length.unwrap_or(d.car_length),
                    speed_kmh: speed_kmh.unwrap_or(d.speed_kmh),
                })
            }
            "moving_forces" => {
                let d = MovingForcesSpec::default();
                TrainSpec::MovingForces(MovingForcesSpec {
                    speed_kmh: speed_kmh.unwrap_or(d.speed_kmh),
                    axles: axles.unwrap_or(d.axles),
                })
            }
            _ => {
                let Some(preset) = preset else {
                    return Err(de::Error::custom(format!(
                        "a {} of kind `preset` needs `name`, one of: {}",
                        self.0.what,
                        presets::NAMES.join(", ")
                    )));
                };
                let speed = speed_kmh.unwrap_or(SprungTrainSpec::default().speed_kmh);
                label.get_or_insert_with(|| preset.name.to_owned());
                TrainSpec::from_preset(&preset, speed)
            }
        };
        Ok((train, label))
    }
}

/// A preset's `name`, looked up as it is read (so an unknown one is
/// reported at `/train/name`).
struct PresetSeed;

impl<'de> DeserializeSeed<'de> for PresetSeed {
    type Value = presets::Preset;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Self::Value, D::Error> {
        let name = String::deserialize(deserializer)?;
        presets::preset(&name).ok_or_else(|| {
            de::Error::custom(format!(
                "unknown train preset `{name}`, expected one of: {} (GET /v1/trains)",
                presets::NAMES.join(", ")
            ))
        })
    }
}

impl<'de> Deserialize<'de> for IrregularitySpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_map(MapVisitor::<IrregularitySpec>(
            "an irregularity object",
            PhantomData,
        ))
    }
}

/// The slots of every irregularity field. `modulation` is doubly optional:
/// absent (the kind's default) differs from `null` (none).
#[derive(Default)]
struct IrregularityFields {
    level: Option<InterferenceLevel>,
    seed: Option<u64>,
    length: Option<f64>,
    omega_min: Option<f64>,
    omega_max: Option<f64>,
    bands: Option<usize>,
    rails: Option<RailsSpec>,
    modulation: Option<Option<ModulationSpec>>,
    amplitude: Option<f64>,
    wavelength: Option<f64>,
    phase: Option<f64>,
    start: Option<f64>,
    spacing: Option<f64>,
    values: Option<Vec<f64>>,
}

impl<'de> Visitor<'de> for MapVisitor<IrregularitySpec> {
    type Value = IrregularitySpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<IrregularitySpec, A::Error> {
        let mut s = IrregularityFields::default();
        let kind = read_tagged(&IRREGULARITY, map, |field, map| {
            match field {
                "level" => s.level = Some(map.next_value()?),
                "seed" => s.seed = Some(map.next_value()?),
                "length" => s.length = Some(map.next_value()?),
                "omega_min" => s.omega_min = Some(map.next_value()?),
                "omega_max" => s.omega_max = Some(map.next_value()?),
                "bands" => s.bands = Some(map.next_value()?),
                "rails" => s.rails = Some(map.next_value()?),
                "modulation" => s.modulation = Some(map.next_value()?),
                "amplitude" => s.amplitude = Some(map.next_value()?),
                "wavelength" => s.wavelength = Some(map.next_value()?),
                "phase" => s.phase = Some(map.next_value()?),
                "start" => s.start = Some(map.next_value()?),
                "spacing" => s.spacing = Some(map.next_value()?),
                "values" => s.values = Some(map.next_value()?),
                _ => unreachable!("`IRREGULARITY` lists `{field}` but no slot reads it"),
            }
            Ok(())
        })?;
        Ok(match IRREGULARITY.name(kind) {
            "german" => {
                let d = GermanSpec::default();
                IrregularitySpec::German(GermanSpec {
                    level: s.level.unwrap_or(d.level),
                    seed: s.seed.unwrap_or(d.seed),
                    length: s.length.unwrap_or(d.length),
                    omega_min: s.omega_min.unwrap_or(d.omega_min),
                    omega_max: s.omega_max.unwrap_or(d.omega_max),
                    bands: s.bands.unwrap_or(d.bands),
                    rails: s.rails.unwrap_or(d.rails),
                    modulation: s.modulation.unwrap_or(d.modulation),
                })
            }
            "none" => IrregularitySpec::None,
            "harmonic" => {
                let d = HarmonicSpec::default();
                IrregularitySpec::Harmonic(HarmonicSpec {
                    amplitude: s.amplitude.unwrap_or(d.amplitude),
                    wavelength: s.wavelength.unwrap_or(d.wavelength),
                    phase: s.phase.unwrap_or(d.phase),
                    modulation: s.modulation.unwrap_or(d.modulation),
                })
            }
            _ => {
                let d = ProfileSpec::default();
                IrregularitySpec::Profile(ProfileSpec {
                    start: s.start.unwrap_or(d.start),
                    spacing: s.spacing.unwrap_or(d.spacing),
                    values: s.values.unwrap_or(d.values),
                    modulation: s.modulation.unwrap_or(d.modulation),
                })
            }
        })
    }
}

/// `cars`: a non-negative integer or a list of car objects, each read in
/// place so an error keeps its index (`/train/cars/2/k_p`); an untagged
/// derive would only say "did not match any variant" at `/train/cars`.
impl<'de> Deserialize<'de> for CarsSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(CarsVisitor)
    }
}

struct CarsVisitor;

impl<'de> Visitor<'de> for CarsVisitor {
    type Value = CarsSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number of cars or a list of cars")
    }

    fn visit_u64<E: de::Error>(self, n: u64) -> Result<CarsSpec, E> {
        usize::try_from(n)
            .map(CarsSpec::Count)
            .map_err(|_| E::invalid_value(de::Unexpected::Unsigned(n), &self))
    }

    fn visit_i64<E: de::Error>(self, n: i64) -> Result<CarsSpec, E> {
        match u64::try_from(n) {
            Ok(n) => self.visit_u64(n),
            Err(_) => Err(E::invalid_value(de::Unexpected::Signed(n), &self)),
        }
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<CarsSpec, A::Error> {
        let mut cars = Vec::new();
        while let Some(car) = seq.next_element::<CarSpec>()? {
            cars.push(car);
        }
        Ok(CarsSpec::List(cars))
    }
}

/// A deserializer through which no struct takes serde's positional form: a
/// derived struct also accepts an array of its fields in order
/// (`["job", {"model": "beam"}]` for a whole spec), which the job document
/// does not allow (API.md, "Job spec": objects only). It wraps every nested
/// deserializer, so the refusal happens wherever the array is, and the path
/// of the error (`serde_path_to_error` outside it) is the array's.
pub(super) struct ObjectsOnly<D>(pub D);

/// What an array in place of an object is told.
const NOT_AN_ARRAY: &str = "must be an object of named fields, not an array";

macro_rules! forward_deserialize {
    ($($method:ident($($arg:ident: $ty:ty),*) -> $wrap:ident;)*) => {$(
        fn $method<V: Visitor<'de>>(self, $($arg: $ty,)* visitor: V) -> Result<V::Value, D::Error> {
            self.0.$method($($arg,)* Wrap::$wrap(visitor))
        }
    )*};
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for ObjectsOnly<D> {
    type Error = D::Error;

    forward_deserialize! {
        deserialize_any() -> any;
        deserialize_bool() -> any;
        deserialize_i8() -> any;
        deserialize_i16() -> any;
        deserialize_i32() -> any;
        deserialize_i64() -> any;
        deserialize_i128() -> any;
        deserialize_u8() -> any;
        deserialize_u16() -> any;
        deserialize_u32() -> any;
        deserialize_u64() -> any;
        deserialize_u128() -> any;
        deserialize_f32() -> any;
        deserialize_f64() -> any;
        deserialize_char() -> any;
        deserialize_str() -> any;
        deserialize_string() -> any;
        deserialize_bytes() -> any;
        deserialize_byte_buf() -> any;
        deserialize_option() -> any;
        deserialize_unit() -> any;
        deserialize_seq() -> any;
        deserialize_map() -> any;
        deserialize_identifier() -> any;
        deserialize_ignored_any() -> any;
        deserialize_unit_struct(name: &'static str) -> any;
        deserialize_newtype_struct(name: &'static str) -> any;
        deserialize_tuple(len: usize) -> any;
        deserialize_tuple_struct(name: &'static str, len: usize) -> any;
        deserialize_struct(name: &'static str, fields: &'static [&'static str]) -> object;
    }

    /// By its name: serde_json says only "expected value" to anything else.
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_any(VariantName {
            inner: visitor,
            variants,
        })
    }

    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// An enum of unit variants, read from one of their names.
struct VariantName<V> {
    inner: V,
    variants: &'static [&'static str],
}

impl<'de, V: Visitor<'de>> Visitor<'de> for VariantName<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let names: Vec<String> = self.variants.iter().map(|v| format!("\"{v}\"")).collect();
        match names.as_slice() {
            [one] => f.write_str(one),
            _ => write!(f, "one of {}", names.join(", ")),
        }
    }

    fn visit_str<E: de::Error>(self, name: &str) -> Result<V::Value, E> {
        self.inner
            .visit_enum(de::value::StrDeserializer::<E>::new(name))
    }

    fn visit_string<E: de::Error>(self, name: String) -> Result<V::Value, E> {
        self.inner
            .visit_enum(de::value::StringDeserializer::<E>::new(name))
    }
}

/// A visitor whose nested input is read through [`ObjectsOnly`]; for a
/// struct (`object`), an array is refused.
struct Wrap<V> {
    inner: V,
    object: bool,
}

impl<V> Wrap<V> {
    fn any(inner: V) -> Self {
        Wrap {
            inner,
            object: false,
        }
    }

    fn object(inner: V) -> Self {
        Wrap {
            inner,
            object: true,
        }
    }
}

macro_rules! forward_visit {
    ($($method:ident($ty:ty);)*) => {$(
        fn $method<E: de::Error>(self, v: $ty) -> Result<V::Value, E> {
            self.inner.$method(v)
        }
    )*};
}

impl<'de, V: Visitor<'de>> Visitor<'de> for Wrap<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.inner.expecting(f)
    }

    forward_visit! {
        visit_bool(bool);
        visit_i64(i64);
        visit_i128(i128);
        visit_u64(u64);
        visit_u128(u128);
        visit_f64(f64);
        visit_char(char);
        visit_str(&str);
        visit_borrowed_str(&'de str);
        visit_string(String);
        visit_bytes(&[u8]);
        visit_borrowed_bytes(&'de [u8]);
        visit_byte_buf(Vec<u8>);
    }

    fn visit_none<E: de::Error>(self) -> Result<V::Value, E> {
        self.inner.visit_none()
    }

    fn visit_unit<E: de::Error>(self) -> Result<V::Value, E> {
        self.inner.visit_unit()
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
        self.inner.visit_some(ObjectsOnly(d))
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
        self.inner.visit_newtype_struct(ObjectsOnly(d))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
        if self.object {
            return Err(de::Error::custom(NOT_AN_ARRAY));
        }
        self.inner.visit_seq(Nested(seq))
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        self.inner.visit_map(Nested(map))
    }

    fn visit_enum<A: de::EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
        self.inner.visit_enum(Nested(data))
    }
}

/// A sequence, map, enum or variant access whose elements are read through
/// [`ObjectsOnly`].
struct Nested<A>(A);

/// A seed that reads its value through [`ObjectsOnly`].
struct Seed<S>(S);

impl<'de, S: DeserializeSeed<'de>> DeserializeSeed<'de> for Seed<S> {
    type Value = S::Value;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<S::Value, D::Error> {
        self.0.deserialize(ObjectsOnly(d))
    }
}

impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for Nested<A> {
    type Error = A::Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, A::Error> {
        self.0.next_element_seed(Seed(seed))
    }

    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for Nested<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        self.0.next_key_seed(Seed(seed))
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, A::Error> {
        self.0.next_value_seed(Seed(seed))
    }

    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

impl<'de, A: de::EnumAccess<'de>> de::EnumAccess<'de> for Nested<A> {
    type Error = A::Error;
    type Variant = Nested<A::Variant>;

    fn variant_seed<T: DeserializeSeed<'de>>(
        self,
        seed: T,
    ) -> Result<(T::Value, Self::Variant), A::Error> {
        let (value, variant) = self.0.variant_seed(Seed(seed))?;
        Ok((value, Nested(variant)))
    }
}

impl<'de, A: de::VariantAccess<'de>> de::VariantAccess<'de> for Nested<A> {
    type Error = A::Error;

    fn unit_variant(self) -> Result<(), A::Error> {
        self.0.unit_variant()
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, A::Error> {
        self.0.newtype_variant_seed(Seed(seed))
    }

    fn tuple_variant<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, A::Error> {
        self.0.tuple_variant(len, Wrap::any(visitor))
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        self.0.struct_variant(fields, Wrap::object(visitor))
    }
}
