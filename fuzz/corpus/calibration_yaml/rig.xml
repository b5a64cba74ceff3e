<?xml version="1.0"?>
<opencv_storage>
<image_width>320</image_width>
<image_height>240</image_height>
<image_width_2>320</image_width_2>
<image_height_2>240</image_height_2>
<K1 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt>
  <data>400. 0. 160. 0. 400. 120. 0. 0. 1.</data></K1>
<D1 type_id="opencv-matrix"><rows>5</rows><cols>1</cols><dt>d</dt><data>0. 0. 0. 0. 0.</data></D1>
<K2 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>f</dt>
  <data>400. 0. 160. 0. 400. 120. 0. 0. 1.</data></K2>
<D2 type_id="opencv-matrix"><rows>5</rows><cols>1</cols><dt>d</dt><data>0. 0. 0. 0. 0.</data></D2>
<R type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt><data>1. 0. 0. 0. 1. 0. 0. 0. 1.</data></R>
<T type_id="opencv-matrix"><rows>3</rows><cols>1</cols><dt>d</dt><data>-120. 0. 0.</data></T>
</opencv_storage>
