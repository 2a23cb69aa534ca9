"""A TLS-terminating relay in front of a plain demlabd, as the reverse proxy of
docs/operations.md: accepts TLS on 127.0.0.1 (CERT, KEY), forwards the bytes to 127.0.0.1:PORT.
Prints "port N" once listening; runs until killed.

    /usr/bin/python3 tls_relay.py CERT KEY PORT
"""
import socket
import ssl
import sys
import threading


def pump(src, dst):
    try:
        while True:
            data = src.recv(65536)
            if not data:
                break
            dst.sendall(data)
    except OSError:
        pass
    finally:
        for s in (src, dst):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass


def serve(tls_conn, target_port):
    try:
        upstream = socket.create_connection(("127.0.0.1", target_port))
    except OSError:
        tls_conn.close()
        return
    threading.Thread(target=pump, args=(tls_conn, upstream), daemon=True).start()
    pump(upstream, tls_conn)


def main():
    cert, key, target_port = sys.argv[1], sys.argv[2], int(sys.argv[3])
    ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    ctx.load_cert_chain(cert, key)
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    listener.bind(("127.0.0.1", 0))
    listener.listen(64)
    print(f"port {listener.getsockname()[1]}", flush=True)
    while True:
        raw, _ = listener.accept()
        try:
            conn = ctx.wrap_socket(raw, server_side=True)
        except (ssl.SSLError, OSError):
            raw.close()  # a client that refused our certificate: nothing to relay
            continue
        threading.Thread(target=serve, args=(conn, target_port), daemon=True).start()


if __name__ == "__main__":
    main()
