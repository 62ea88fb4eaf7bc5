//! `icmpg models fetch minilm` against a loopback server standing in for the
//! hub: files land in the cache, sizes and hashes are checked, a corrupt
//! download leaves nothing behind, and no server gives a clear message.

use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;

/// Serves `files` (path -> (body, declared sha256)) until the test ends.
fn serve(files: HashMap<String, (Vec<u8>, String)>) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(mut stream) = stream else { continue };
            let mut reader = BufReader::new(stream.try_clone().expect("clone"));
            let mut request = String::new();
            if reader.read_line(&mut request).is_err() {
                continue;
            }
            let mut line = String::new();
            while reader.read_line(&mut line).is_ok_and(|n| n > 2) {
                line.clear();
            }
            let path = request.split_whitespace().nth(1).unwrap_or("/").to_string();
            let reply = match files.get(&path) {
                Some((body, sha)) => {
                    let head = format!(
                        "HTTP/1.1 200 OK\r\nContent-Length: {}\r\nX-Linked-Size: {}\r\nX-Linked-Etag: \"{sha}\"\r\nConnection: close\r\n\r\n",
                        body.len(),
                        body.len()
                    );
                    [head.into_bytes(), body.clone()].concat()
                }
                None => b"HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
                    .to_vec(),
            };
            let _ = stream.write_all(&reply);
        }
    });
    format!("http://{addr}/repo")
}

fn sha(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))
}

fn fetch(home: &std::path::Path, base: &str) -> std::process::Output {
    crate::common::command(home)
        .args(["models", "fetch", "minilm"])
        .env("ICMPG_MODELS_URL", base)
        .output()
        .expect("runs")
}

fn model_files() -> (Vec<u8>, Vec<u8>, Option<tempfile::TempDir>) {
    // The tiny sentence encoder when the onnx package is there, so the
    // fetched folder can be loaded; any bytes serve the transfer checks.
    match crate::common::onnx::models() {
        Some(dir) => {
            let m = std::fs::read(dir.path().join("text/model.onnx")).expect("model");
            let t = std::fs::read(dir.path().join("text/tokenizer.json")).expect("tokenizer");
            (m, t, Some(dir))
        }
        None => (vec![7u8; 50_000], b"{}".to_vec(), None),
    }
}

#[test]
fn fetch_puts_checked_files_in_the_cache() {
    let (model, tokenizer, fixture) = model_files();
    let files = HashMap::from([
        (
            "/repo/onnx/model.onnx".to_string(),
            (model.clone(), sha(&model)),
        ),
        (
            "/repo/tokenizer.json".to_string(),
            (tokenizer.clone(), sha(&tokenizer)),
        ),
    ]);
    let mut files = files;
    // The safetensors set beside the ONNX export; fetch checks only sizes and hashes.
    for name in ["config.json", "model.safetensors", "1_Pooling/config.json"] {
        files.insert(format!("/repo/{name}"), (b"{}".to_vec(), sha(b"{}")));
    }
    let base = serve(files);
    let home = crate::common::temp_home();
    let out = fetch(home.path(), &base);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let dir = home.path().join("cache/models/minilm");
    assert_eq!(std::fs::read(dir.join("model.onnx")).expect("model"), model);
    assert_eq!(
        std::fs::read(dir.join("tokenizer.json")).expect("tokenizer"),
        tokenizer
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).expect("manifest"))
            .expect("JSON");
    assert_eq!(manifest["model.onnx"]["sha256"], sha(&model));
    assert_eq!(manifest["model.onnx"]["size"], model.len());
    assert!(stderr.contains(&sha(&model)), "{stderr}");
    // A second fetch finds the files and downloads nothing.
    let again = fetch(home.path(), &base);
    assert!(String::from_utf8_lossy(&again.stderr).contains("already there"));
    if fixture.is_some() && crate::common::onnx::onnx_runtime() {
        let enc =
            icmpg::text::onnx::OnnxTextEncoder::load(&dir, None, 16).expect("fetched model loads");
        assert_eq!(
            icmpg::text::TextEncoder::encode(&enc, "jump"),
            vec![0.0, 1.0, 0.0, 0.0]
        );
    }
}

#[test]
fn a_corrupt_download_is_refused_and_leaves_nothing() {
    let model = vec![1u8; 4096];
    let files = HashMap::from([
        (
            "/repo/onnx/model.onnx".to_string(),
            (model, sha(b"something else")),
        ),
        (
            "/repo/tokenizer.json".to_string(),
            (b"{}".to_vec(), sha(b"{}")),
        ),
    ]);
    let base = serve(files);
    let home = crate::common::temp_home();
    let out = fetch(home.path(), &base);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("sha256") && stderr.contains("corrupt"),
        "{stderr}"
    );
    let dir = home.path().join("cache/models/minilm");
    let left: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn without_a_server_it_says_what_to_do() {
    // A port that was free a moment ago: nothing listens there.
    let port = TcpListener::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("addr")
        .port();
    let home = crate::common::temp_home();
    let out = fetch(home.path(), &format!("http://127.0.0.1:{port}"));
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("cannot reach") && stderr.contains("ICMPG_MODELS_URL"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let missing = serve(HashMap::new());
    let out = fetch(home.path(), &missing);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains("404"), "{stderr}");
}
