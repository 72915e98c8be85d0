"""Throw-away certificates for TLS tests, made with the openssl command line (no Python crypto
dependency). Every certificate carries subjectAltName 127.0.0.1 and localhost (the Zenoh TLS
link checks the name it connects to) and both server and client usage (an island listens for
fellow islands and connects to the coordinator with the same certificate)."""
from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

__all__ = ["CertificateAuthority", "Certificate", "have_openssl"]


def have_openssl() -> bool:
    return shutil.which("openssl") is not None


def _openssl(*args: str | Path) -> None:
    subprocess.run(["openssl", *map(str, args)], check=True, capture_output=True, timeout=30)


def _key(path: Path) -> None:
    _openssl("genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out", path)


@dataclass(frozen=True)
class Certificate:
    cert: Path
    key: Path


@dataclass(frozen=True)
class CertificateAuthority:
    cert: Path
    key: Path

    @classmethod
    def create(cls, directory: Path, name: str = "ca") -> "CertificateAuthority":
        directory.mkdir(parents=True, exist_ok=True)
        key, cert = directory / f"{name}-key.pem", directory / f"{name}.pem"
        _key(key)
        _openssl("req", "-x509", "-new", "-key", key, "-out", cert, "-days", "2", "-subj", f"/CN=wrnsga test {name}",
                 "-addext", "basicConstraints=critical,CA:TRUE", "-addext", "keyUsage=critical,keyCertSign,cRLSign")
        return cls(cert, key)

    def issue(self, directory: Path, common_name: str, file_stem: str | None = None) -> Certificate:
        stem = file_stem or common_name
        key, csr, cert = directory / f"{stem}-key.pem", directory / f"{stem}.csr", directory / f"{stem}.pem"
        ext = directory / f"{stem}.ext"
        ext.write_text("basicConstraints=CA:FALSE\n"
                       "keyUsage=critical,digitalSignature,keyEncipherment\n"
                       "extendedKeyUsage=serverAuth,clientAuth\n"
                       "subjectAltName=IP:127.0.0.1,DNS:localhost\n")
        _key(key)
        _openssl("req", "-new", "-key", key, "-out", csr, "-subj", f"/CN={common_name}")
        _openssl("x509", "-req", "-in", csr, "-CA", self.cert, "-CAkey", self.key, "-CAcreateserial",
                 "-out", cert, "-days", "2", "-extfile", ext)
        return Certificate(cert, key)
