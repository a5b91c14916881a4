//! Where in a model file serde stopped: the path of keys to the error, so that a message names the field.

use super::{error, ModelFileError};

/// A serde error as a [`ModelFileError`] naming the field: serde gives the position of the error (and names a
/// missing or unknown field in its message), the path of keys to that position is read off the text.
pub(super) fn json_error(text: &str, e: &serde_json::Error) -> ModelFileError {
    let message = e.to_string();
    if e.line() == 0 || e.is_syntax() || e.is_eof() {
        return error("file", message);
    }
    let offset: usize = text
        .split_inclusive('\n')
        .take(e.line() - 1)
        .map(str::len)
        .sum::<usize>()
        + e.column();
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.split_once('`'))
        .map(|(name, _)| name.to_string());
    // serde reports a missing field just past the object's closing brace: look from inside the object.
    let offset = if missing.is_some() {
        offset.saturating_sub(1)
    } else {
        offset
    };
    let mut path = json_path_at(&text[..offset.min(text.len())], missing.is_none());
    if let Some(name) = missing {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(&name);
    }
    if path.is_empty() {
        path.push_str("file");
    }
    error(path, message)
}

/// The path of keys and indices (`linear.a[0][1]`) of the value being read at the end of `text`, a prefix of
/// a JSON document; without the innermost object's last key when `innermost_key` is false (the path of the
/// object itself).
fn json_path_at(text: &str, innermost_key: bool) -> String {
    enum Frame {
        Object(Option<String>),
        Array(usize),
    }
    let mut frames: Vec<Frame> = Vec::new();
    let mut expect_key = false;
    let mut string: Option<(String, bool)> = None;
    let mut escaped = false;
    for ch in text.chars() {
        if let Some((content, is_key)) = string.as_mut() {
            if escaped {
                escaped = false;
                content.push(ch);
            } else if ch == '\\' {
                escaped = true;
            } else if ch == '"' {
                if *is_key {
                    if let Some(Frame::Object(key)) = frames.last_mut() {
                        *key = Some(std::mem::take(content));
                    }
                }
                string = None;
            } else {
                content.push(ch);
            }
            continue;
        }
        match ch {
            '"' => string = Some((String::new(), expect_key)),
            '{' => {
                frames.push(Frame::Object(None));
                expect_key = true;
            }
            '[' => frames.push(Frame::Array(0)),
            '}' | ']' => {
                frames.pop();
            }
            ',' => match frames.last_mut() {
                Some(Frame::Array(index)) => *index += 1,
                Some(Frame::Object(_)) => expect_key = true,
                None => {}
            },
            ':' => expect_key = false,
            _ => {}
        }
    }
    if !innermost_key {
        if let Some(Frame::Object(key)) = frames.last_mut() {
            *key = None;
        }
    }
    let mut path = String::new();
    for frame in &frames {
        match frame {
            Frame::Object(Some(key)) => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key);
            }
            Frame::Object(None) => {}
            Frame::Array(index) => path.push_str(&format!("[{index}]")),
        }
    }
    path
}
