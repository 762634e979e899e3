<?xml version="1.0" encoding="utf-8"?>
<!-- taut study model (CASPR schema, taut's own numbers): a 6-DoF cable-driven parallel robot, 8 cables, 4 x 3 x 2.5 m frame -->
<cables default_cable_set="crossed">
  <cable_set id="crossed">
    <cable_ideal name="cable 1" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 -0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 -0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 -1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 4" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 -1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 5" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 -0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 6" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 -0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 7" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 -1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 8" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 -1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
  <cable_set id="parallel">
    <cable_ideal name="cable 1" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 -1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 -0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 4" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 -1.5 2.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 -0.12 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 5" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 6" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 7" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-2.0 -1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 -0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 8" attachment_reference="com">
      <properties>
        <force_min>20</force_min>
        <force_max>1500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>2.0 -1.5 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 -0.12 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
