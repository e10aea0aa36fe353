//! numpy in and out: Python sequences or arrays to flat `f64` buffers (via `numpy.asarray`, so
//! lists, tuples and arrays of any numeric dtype are taken), and flat buffers to new arrays.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors;

/// `obj` as a float64 array of any shape: its numbers (C order) and its shape.
fn as_f64(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|e| errors::config(py, what, format!("is not an array of numbers ({e})")))?;
    let arr: PyReadonlyArrayDyn<'_, f64> = arr.extract()?;
    let shape = arr.shape().to_vec();
    let data = arr.as_array().iter().copied().collect();
    Ok((data, shape))
}

/// A vector of numbers (any 1-D sequence).
pub(crate) fn vector(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let (data, shape) = as_f64(py, obj, what)?;
    if shape.len() != 1 {
        return Err(errors::config(py, what, format!("has shape {shape:?}; it must be a 1-D sequence of numbers")));
    }
    Ok(data)
}

/// A matrix of numbers (any 2-D sequence with at least one column): its numbers row by row, its
/// rows and its columns.
pub(crate) fn matrix(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<f64>, usize, usize)> {
    let (data, shape) = as_f64(py, obj, what)?;
    match shape.as_slice() {
        [rows, cols] if *cols > 0 => Ok((data, *rows, *cols)),
        _ => Err(errors::config(py, what, format!("has shape {shape:?}; it must be (k, columns), columns ≥ 1"))),
    }
}

/// A new `rows × cols` float64 array from row-major `data`.
pub(crate) fn array2<'py>(py: Python<'py>, data: Vec<f64>, rows: usize, cols: usize) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_vec((rows, cols), data).expect("the data holds rows × cols numbers").into_pyarray(py)
}

/// A new `rows × cols` float32 array from row-major `data`.
pub(crate) fn array2_f32<'py>(py: Python<'py>, data: Vec<f32>, rows: usize, cols: usize) -> Bound<'py, PyArray2<f32>> {
    Array2::from_shape_vec((rows, cols), data).expect("the data holds rows × cols numbers").into_pyarray(py)
}

/// A new `rows × cols` bool array from row-major `data`.
pub(crate) fn array2_bool<'py>(
    py: Python<'py>,
    data: Vec<bool>,
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArray2<bool>> {
    Array2::from_shape_vec((rows, cols), data).expect("the data holds rows × cols values").into_pyarray(py)
}

/// A new `a × b × c` float64 array from row-major `data`.
pub(crate) fn array3<'py>(py: Python<'py>, data: Vec<f64>, shape: (usize, usize, usize)) -> Bound<'py, PyArray3<f64>> {
    Array3::from_shape_vec(shape, data).expect("the data holds a × b × c numbers").into_pyarray(py)
}

/// A new 1-D array.
pub(crate) fn array1<'py, T: numpy::Element>(py: Python<'py>, data: Vec<T>) -> Bound<'py, PyArray1<T>> {
    data.into_pyarray(py)
}
