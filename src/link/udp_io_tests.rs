//! Tests of the UDP socket layer: batches both ways, packing, truncation,
//! and the kernel's reports of unreachable peers.

use super::*;
use crate::link::udp_out::{UdpOut, MAX_PACKED_DATAGRAM_BYTES};
use crate::link::LinkCounters;
use std::sync::Arc;

#[test]
fn reach_goes_quiet_and_comes_back() {
    let r = Reach::default();
    assert!(!r.is_quiet());
    r.quiet_for(Duration::from_millis(30));
    assert!(r.is_quiet());
    std::thread::sleep(Duration::from_millis(40));
    assert!(!r.is_quiet());
    r.gone();
    assert!(r.is_quiet());
    r.back();
    assert!(!r.is_quiet());
}

#[tokio::test]
async fn batches_go_out_and_come_in_and_dead_peers_are_reported() {
    let any: SocketAddr = "127.0.0.1:0".parse().unwrap();
    let a = Arc::new(UdpSock::bind(any, "a").unwrap());
    let b = UdpSock::bind(any, "b").unwrap();
    let to = b.local_addr().unwrap();
    let out = UdpOut::new(a.clone(), false);
    let c = Arc::new(LinkCounters::default());
    // More than one send chunk and more than one receive batch.
    for i in 0..100u8 {
        out.push(to, &[i; 20], &c);
    }
    out.flush();
    assert_eq!(c.frames_out.load(Ordering::Relaxed), 100);
    let mut batch = RecvBatch::default();
    let mut seen = Vec::new();
    let mut errs = Vec::new();
    while seen.len() < 100 {
        batch.recv(&b, &mut errs).await.unwrap();
        seen.extend(batch.iter().map(|(from, d, _)| {
            assert_eq!(from, a.local_addr().unwrap());
            assert_eq!(d.len(), 20);
            d[0]
        }));
    }
    assert_eq!(seen, (0..100).collect::<Vec<u8>>());
    assert!(errs.is_empty());
    // A datagram sent after the socket was emptied still wakes it.
    out.push(to, b"late", &c);
    out.flush();
    let n = tokio::time::timeout(Duration::from_secs(2), batch.recv(&b, &mut errs))
        .await
        .expect("woken by a datagram after the socket was emptied")
        .unwrap();
    assert_eq!(n, 1);
    assert_eq!(batch.iter().next().unwrap().1, b"late");
    // Nobody listens there any more: the kernel says so, and the
    // report wakes the sender's socket.
    drop(b);
    out.push(to, b"hello", &c);
    out.flush();
    let mut errs = Vec::new();
    let mut batch = RecvBatch::default();
    let n = tokio::time::timeout(Duration::from_secs(2), batch.recv(&a, &mut errs))
        .await
        .expect("woken by the error report")
        .unwrap();
    assert_eq!(n, 0);
    assert_eq!(errs, vec![(to, Errno::ECONNREFUSED)]);
}

#[tokio::test]
async fn frames_for_one_peer_share_datagrams_up_to_the_limit() {
    let any: SocketAddr = "127.0.0.1:0".parse().unwrap();
    let a = Arc::new(UdpSock::bind(any, "a").unwrap());
    let b = UdpSock::bind(any, "b").unwrap();
    let c2 = UdpSock::bind(any, "c").unwrap();
    let out = UdpOut::new(a.clone(), true);
    let (cb, cc) = (
        Arc::new(LinkCounters::default()),
        Arc::new(LinkCounters::default()),
    );
    let (to_b, to_c) = (b.local_addr().unwrap(), c2.local_addr().unwrap());
    // 100 frames of 20 bytes for b: 60 fill the first datagram (1200
    // bytes), 40 the second. One for c among them goes in a datagram of
    // its own and splits nothing.
    for i in 0..100u8 {
        out.push(to_b, &[i; 20], &cb);
        if i == 69 {
            out.push(to_c, &[255; 20], &cc);
        }
    }
    out.flush();
    assert_eq!(cb.frames_out.load(Ordering::Relaxed), 100);
    assert_eq!(cb.bytes_out.load(Ordering::Relaxed), 2000);
    assert_eq!(cc.frames_out.load(Ordering::Relaxed), 1);
    let mut batch = RecvBatch::default();
    let mut errs = Vec::new();
    let mut sizes = Vec::new();
    let mut bytes = Vec::new();
    while bytes.len() < 2000 {
        batch.recv(&b, &mut errs).await.unwrap();
        for (_, d, _) in batch.iter() {
            sizes.push(d.len());
            bytes.extend_from_slice(d);
        }
    }
    assert_eq!(sizes, vec![MAX_PACKED_DATAGRAM_BYTES, 800]);
    let firsts: Vec<u8> = bytes.chunks(20).map(|f| f[0]).collect();
    assert_eq!(firsts, (0..100).collect::<Vec<u8>>(), "order kept");
    // Without packing, a datagram per frame.
    let out = UdpOut::new(a.clone(), false);
    for i in 0..3u8 {
        out.push(to_c, &[i; 20], &cc);
    }
    out.flush();
    let mut n = 0;
    while n < 4 {
        batch.recv(&c2, &mut errs).await.unwrap();
        for (_, d, _) in batch.iter() {
            assert_eq!(d.len(), 20);
            n += 1;
        }
    }
}

#[tokio::test]
async fn a_datagram_longer_than_a_slot_is_marked_truncated() {
    let any: SocketAddr = "127.0.0.1:0".parse().unwrap();
    let b = UdpSock::bind(any, "b").unwrap();
    let a = std::net::UdpSocket::bind(any).unwrap();
    a.send_to(&vec![7u8; MAX_DATAGRAM_BYTES + 10], b.local_addr().unwrap())
        .unwrap();
    let mut batch = RecvBatch::default();
    let mut errs = Vec::new();
    assert_eq!(batch.recv(&b, &mut errs).await.unwrap(), 1);
    let (_, d, truncated) = batch.iter().next().unwrap();
    assert_eq!(d.len(), MAX_DATAGRAM_BYTES);
    assert!(truncated);
}
