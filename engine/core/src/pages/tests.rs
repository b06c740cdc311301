use super::*;

#[test]
fn zeroed_buffers_of_every_size_are_zero_writable_and_compare_by_contents() {
    // Empty, small (an ordinary allocation), just below and above the mapping's threshold,
    // and over several huge pages with a partly used last one.
    for n in [
        0usize,
        1,
        1000,
        ZEROED_MAPPED_FROM / 2 - 1,
        ZEROED_MAPPED_FROM / 2 + 3,
        1_234_567,
    ] {
        let mut b = PageBuf::<u16>::zeroed(n);
        assert_eq!(b.len(), n);
        assert_eq!(
            b.is_mapped(),
            HUGE_PAGES_AVAILABLE && 2 * n >= ZEROED_MAPPED_FROM
        );
        assert!(b.iter().all(|&v| v == 0), "{n}");
        for (i, v) in (&mut b).into_iter().enumerate() {
            *v = i as u16;
        }
        let c = b.clone();
        assert_eq!(c, b);
        assert_eq!(c.is_mapped(), HUGE_PAGES_AVAILABLE && 2 * n >= HUGE_PAGE);
        if let Some(last) = b.last_mut() {
            *last = last.wrapping_add(1);
            assert_ne!(c, b);
        }
    }
}

#[test]
fn vectors_and_iterators_convert_without_changing_the_contents() {
    let v = vec![1u16, 2, 3];
    let b: PageBuf<u16> = v.clone().into();
    assert_eq!(&b[..], &v[..]);
    assert!(!b.is_mapped());
    let c: PageBuf<u16> = v.iter().map(|x| x * 2).collect();
    assert_eq!(&c[..], &[2, 4, 6]);
    assert_eq!(format!("{c:?}"), "[2, 4, 6]");
    assert_eq!((&c).into_iter().count(), 3);
    assert!(PageBuf::<u16>::default().is_empty());
}

#[test]
fn pushes_grow_from_heap_memory_into_a_mapping_and_keep_every_element() {
    let mut b = PageBuf::<u64>::with_capacity(3);
    assert!(!b.is_mapped());
    for i in 0..300_000u64 {
        b.push(i * 7);
    }
    assert_eq!(b.len(), 300_000);
    assert!(b.iter().enumerate().all(|(i, &x)| x == i as u64 * 7));
    // 2.4 MB of elements: past one huge page.
    assert_eq!(b.is_mapped(), HUGE_PAGES_AVAILABLE);
    let c = b.clone();
    assert_eq!(&c[..], &b[..]);
    b[5] = 1;
    assert_eq!(b[5], 1);
    assert_eq!(c[5], 35);
    let e = PageBuf::<u32>::with_capacity(0);
    assert!(e.is_empty());
    let _ = e.clone();
    // A vector's memory grows too.
    let mut v: PageBuf<u8> = vec![9u8].into();
    for i in 0..100u8 {
        v.push(i);
    }
    assert_eq!(v.len(), 101);
    assert_eq!((v[0], v[100]), (9, 99));
}

#[test]
fn zero_sized_elements_need_no_memory() {
    let mut b = PageBuf::<()>::with_capacity(10);
    for _ in 0..1000 {
        b.push(());
    }
    assert_eq!(b.len(), 1000);
    assert!(!b.is_mapped());
    assert_eq!(b.clone().len(), 1000);
}
