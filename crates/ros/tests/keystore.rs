//! `make keystore` (scripts/keystore.sh): a keystore in SROS2's layout whose certificates and
//! signed documents openssl verifies against its CA, with the permissions each enclave's policy
//! gives (the operator may publish the confirmation, the viewer may not).

use std::path::Path;
use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn openssl(args: &[&str]) -> (bool, String) {
    let out = Command::new("openssl").args(args).output().expect("openssl runs");
    (out.status.success(), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
}

#[test]
fn the_keystore_s_certificates_and_signed_documents_verify_against_its_ca() {
    if Command::new("openssl").arg("version").output().is_err() {
        eprintln!("skipped: openssl is not installed");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let ks = dir.path().join("keystore");
    let out = Command::new(Path::new(ROOT).join("scripts/keystore.sh")).arg(&ks).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ca = ks.join("public/ca.cert.pem");
    let ca = ca.to_str().unwrap();
    for enclave in ["assist", "auto", "sim", "operator", "viewer"] {
        let e = ks.join("enclaves/rung").join(enclave);
        // The files RustDDS (and SROS2's rmw) read from an enclave.
        for f in [
            "identity_ca.cert.pem",
            "cert.pem",
            "key.pem",
            "permissions_ca.cert.pem",
            "governance.p7s",
            "permissions.p7s",
        ] {
            assert!(e.join(f).is_file(), "{enclave}: no {f}");
        }
        let cert = e.join("cert.pem");
        let (ok, text) = openssl(&["verify", "-CAfile", ca, cert.to_str().unwrap()]);
        assert!(ok && text.contains(": OK"), "{enclave}: {text}");
        let (_, subject) = openssl(&["x509", "-in", cert.to_str().unwrap(), "-noout", "-subject"]);
        assert!(subject.contains(&format!("CN = /rung/{enclave}")), "{subject}");
        for doc in ["governance.p7s", "permissions.p7s"] {
            let (ok, text) = openssl(&[
                "smime",
                "-verify",
                "-in",
                e.join(doc).to_str().unwrap(),
                "-CAfile",
                ca,
                "-out",
                "/dev/null",
            ]);
            assert!(ok && text.contains("Verification successful"), "{enclave} {doc}: {text}");
        }
        let permissions = std::fs::read_to_string(e.join("permissions.xml")).unwrap();
        assert!(permissions.contains(&format!("<subject_name>CN=/rung/{enclave}</subject_name>")), "{permissions}");
        let publishes_confirm = permissions.contains("<topic>rt/rung/confirm</topic>")
            || permissions.contains("<topic>*</topic>\n          </topics>\n        </publish>");
        assert_eq!(publishes_confirm, enclave != "viewer", "{enclave}: {permissions}");
    }
    // A document signed by another CA does not verify against this one.
    let other = dir.path().join("other");
    assert!(Command::new(Path::new(ROOT).join("scripts/keystore.sh"))
        .arg(&other)
        .arg("/rung/viewer:viewer")
        .output()
        .unwrap()
        .status
        .success());
    let foreign = other.join("enclaves/rung/viewer/permissions.p7s");
    let (ok, _) = openssl(&["smime", "-verify", "-in", foreign.to_str().unwrap(), "-CAfile", ca, "-out", "/dev/null"]);
    assert!(!ok, "a permissions document of another CA verified");
    let governance = std::fs::read_to_string(ks.join("enclaves/governance.xml")).unwrap();
    assert!(governance.contains("<allow_unauthenticated_participants>false</allow_unauthenticated_participants>"));
    assert!(governance.contains("<enable_write_access_control>true</enable_write_access_control>"));
}
