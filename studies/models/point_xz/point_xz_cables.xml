<?xml version="1.0" encoding="utf-8"?>
<!-- taut study model (CASPR schema, taut's own numbers): a point mass moving in the xz plane, 4 cables -->
<cables default_cable_set="corners">
  <cable_set id="corners">
    <cable_ideal name="cable 1" attachment_reference="com">
      <properties>
        <force_min>5</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0 0 0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0 0 0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="com">
      <properties>
        <force_min>5</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2 0 0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0 0 0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="com">
      <properties>
        <force_min>5</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2 0 2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0 0 0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 4" attachment_reference="com">
      <properties>
        <force_min>5</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0 0 2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0 0 0</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
