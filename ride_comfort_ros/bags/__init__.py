# Copyright 2026 ride_comfort_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Bags: file formats and codecs, with no science in them.

What lives here: the MCAP writer and chunk reader (``mcap_writer``, ``mcap_chunks``), the bag
writer with its staging and provenance hooks (``writer``), the reader for every bag format
(``reader``) and the fixed-layout CDR codec (``cdr``).

It may import the shared base only.
"""
