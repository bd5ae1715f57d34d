"""The learner's tables: projection search, cluster knoxels and grounded concepts (4.7-4.9)."""

from pandera.typing import Series

from knoxel.schemas._base import Table, col


class Projections(Table):
    """Every projection the search considered, from concrete to general."""

    projection_id: Series[int] = col("row id; also the order in which projections were considered", ge=0)
    level: Series[int] = col("number of property dimensions dropped (0 = identity projection)", ge=0)
    src_properties: Series[str] = col("source property dimensions kept, comma-separated ('' = none)")
    tgt_properties: Series[str] = col("target property dimensions kept, comma-separated")
    relation_domain: Series[str] = col("the relation dimensions kept (a prototype's domain name)")
    evaluated: Series[bool] = col("clustered (true) or pruned because it cannot yield a cluster (false)")
    n_clusters: Series[int] = col("clusters found that hold at least min_events key events", ge=0)
    seconds: Series[float] = col("wall time spent on this projection (s)", ge=0)
    chosen: Series[bool] = col("the search stopped at this projection's level and it yields a cluster that passes "
                               "its relation prototype (or an absolute-position cluster); clusters.kept says "
                               "which of its clusters become concepts")


class Memberships(Table):
    """Which knoxels form each cluster found at the level where the search stopped."""

    cluster_id: Series[int] = col("cluster id", ge=0)
    projection_id: Series[int] = col("the projection it was found under", ge=0)
    knoxel_id: Series[int] = col("a member knoxel", ge=0)


class Clusters(Table):
    """Cluster knoxels: the mean of each cluster, and its relation prototype membership."""

    cluster_id: Series[int] = col("cluster id", ge=0)
    projection_id: Series[int] = col("the projection it was found under", ge=0)
    n_knoxels: Series[int] = col("member knoxels", ge=1)
    n_events: Series[int] = col("distinct key frames among the members", ge=1)
    src_color: Series[str] = col("source colour constant, null where the projection drops it", nullable=True)
    src_shape: Series[str] = col("source shape constant, or null", nullable=True)
    src_instance_of: Series[str] = col("source class constant, or null", nullable=True)
    tgt_color: Series[str] = col("target colour constant, or null", nullable=True)
    tgt_shape: Series[str] = col("target shape constant, or null", nullable=True)
    tgt_instance_of: Series[str] = col("target class constant, or null", nullable=True)
    target_kind: Series[str] = col("object | origin", isin=["object", "origin"])
    dx: Series[float] = col("mean dx of the members (m)")
    dy: Series[float] = col("mean dy (m)")
    dz: Series[float] = col("mean dz (m)")
    gap_z: Series[float] = col("mean gap in z (m)")
    ix: Series[float] = col("mean x intersection fraction")
    iy: Series[float] = col("mean y intersection fraction")
    iz: Series[float] = col("mean z intersection fraction")
    relation: Series[str] = col("relation prototype it is a member of (on | in | at), null if none", nullable=True)
    prototype_distance: Series[float] = col("weighted distance to that prototype, in radii (<= 1 is member)", ge=0, nullable=True)
    kept: Series[bool] = col("becomes a concept (member of a prototype, or an origin concept)")


class Concepts(Table):
    """Learned concepts, grounded and ready for PDDL (one row per concept)."""

    concept_id: Series[int] = col("concept id", ge=0)
    cluster_id: Series[int] = col("the cluster it was grounded from", ge=0)
    relation: Series[str] = col("grounded relation predicate: on | in | at")
    source: Series[str] = col("JSON object: source property name -> constant (P_s)")
    target: Series[str] = col("JSON object: target property name -> constant (P_t); for 'at', the desk place")
    words: Series[str] = col("the concept as an English instruction")
