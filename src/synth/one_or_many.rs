//! Serde form of a list that older files hold as one value: a one-element list is written as its element
//! (so a two-span bridge's `depth_peak` or `foundation` reads as before, and older tooling reads it), any
//! other length as an array; reading takes a bare value, an array or `null` (none).

use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Deserialize)]
#[serde(untagged)]
enum Form<T> {
    Many(Vec<T>),
    One(T),
}

pub fn serialize<T: Serialize, S: Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
    match v {
        [one] => one.serialize(s),
        many => many.serialize(s),
    }
}

pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
    Ok(match Option::<Form<T>>::deserialize(d)? {
        None => Vec::new(),
        Some(Form::One(v)) => vec![v],
        Some(Form::Many(v)) => v,
    })
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Holder {
        #[serde(with = "super", default)]
        v: Vec<f64>,
    }

    #[test]
    fn one_is_a_bare_value_others_an_array_and_null_is_none() {
        let text = |v: Vec<f64>| serde_json::to_string(&Holder { v }).unwrap_or_default();
        assert_eq!(text(vec![65.0]), r#"{"v":65.0}"#);
        assert_eq!(text(vec![1.0, 2.0]), r#"{"v":[1.0,2.0]}"#);
        assert_eq!(text(vec![]), r#"{"v":[]}"#);
        for (json, v) in [(r#"{"v":65.0}"#, vec![65.0]), (r#"{"v":[1,2]}"#, vec![1.0, 2.0]), (r#"{"v":null}"#, vec![])]
        {
            assert_eq!(serde_json::from_str::<Holder>(json).ok(), Some(Holder { v }), "{json}");
        }
    }
}
